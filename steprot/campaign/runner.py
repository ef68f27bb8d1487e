"""A campaign: the scenario's grid × its stored crowds, executed, stored, tabulated, plotted.

``run_campaign`` skips the runs whose record is already in the output directory (resume),
executes the others on the chosen backend, stores each record as soon as it arrives, and
writes the tables and Fig. 5 once every run is in. Tables are sorted canonically by
(method, Δθ, I, crowd), so they do not depend on the completion order.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tqdm import tqdm

from steprot.campaign.execute import RunTask, execute_run
from steprot.campaign.executors import run_dask, run_local
from steprot.campaign.figures import fig5
from steprot.campaign.records import (
    RESULT_COLUMNS,
    SOCIAL_COLUMNS,
    TIMING_COLUMNS,
    RunKey,
    RunRecord,
)
from steprot.campaign.store import CampaignStore, csv_text
from steprot.campaign.summary import SUMMARY_COLUMNS, GroupSummary, json_summary, summarise
from steprot.errors import ConfigError
from steprot.plants.wholebody.profile import reference_speed
from steprot.resources import robot_names
from steprot.scenario import Scenario

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class CampaignResult:
    """What a campaign produced.

    Attributes:
        out_dir: Output directory.
        records: Every run's record, in canonical order.
        summary: One row per (method, Δθ, I).
        wall_s: Wall time of this invocation [s].
        executed: Runs executed by this invocation.
        resumed: Runs found finished in the directory.
    """

    out_dir: Path
    records: tuple[RunRecord, ...]
    summary: tuple[GroupSummary, ...]
    wall_s: float
    executed: int
    resumed: int

    def to_json(self) -> dict[str, Any]:
        """The ``--json`` document."""
        return {
            "runs": len(self.records),
            "wall_s": self.wall_s,
            "summary": json_summary(self.summary),
        }


def campaign_keys(scenario: Scenario) -> list[RunKey]:
    """Every run of a scenario's campaign, in canonical order (:meth:`RunKey.order`)."""
    return sorted(
        (
            RunKey(m, d, i, c, navigation)
            for m, d, i in scenario.grid.points()
            for navigation in scenario.grid.navigation
            for c in range(scenario.crowd_count)
        ),
        key=RunKey.order,
    )


def at_robot_speed(scenario: Scenario) -> Scenario:
    """``scenario`` walked at its robot's own speed, as the whole-body walk does.

    When ``[robot] profile`` (or ``--robot``) names a robot folder whose ``wholebody.toml``
    sets ``[reference] speed`` (G1: 0.25 m/s), that speed replaces the scenario's, in the
    scenario's direction: the reduced model then plans the walk the whole body would be
    asked. Talos and Table I have none and keep the scenario's. A scenario already at that
    speed is returned as it is.
    """
    if scenario.robot_profile not in robot_names():
        return scenario
    speed = reference_speed(scenario.robot_profile)
    vx, vy = scenario.reference_velocity
    norm = math.hypot(vx, vy)
    if speed is None or norm == 0.0 or math.isclose(speed, norm):
        return scenario
    log.warning(
        "%s walks at its own speed, %.2f m/s (its wholebody.toml [reference] speed), "
        "instead of the scenario's %.2f m/s",
        scenario.robot_profile,
        speed,
        norm,
    )
    scale = speed / norm
    return dataclasses.replace(scenario, reference_velocity=(vx * scale, vy * scale))


def run_campaign(
    scenario: Scenario,
    out_dir: Path,
    *,
    workers: int | None = None,
    scheduler: Any = None,
    save_runs: bool = False,
    progress: bool = False,
    on_record: Callable[[RunRecord], None] | None = None,
) -> CampaignResult:
    """Execute (or resume) a scenario's campaign and write its results.

    Args:
        scenario: The resolved scenario (grid, crowds, seed); a robot with its own speed
            walks at it (:func:`at_robot_speed`).
        out_dir: Output directory (see :mod:`steprot.campaign.store`).
        workers: Local processes (default: every core); with a Dask ``"local"`` scheduler,
            the LocalCluster's workers.
        scheduler: ``None`` for the local process pool, ``"local"`` for a Dask
            LocalCluster, a ``tcp://HOST:PORT`` address, or a ``distributed.Client``.
        save_runs: Also save each run's trajectory (``trajectories/*.npz``).
        progress: Show a progress bar on stderr.
        on_record: Called with each record once it is stored (e.g. to stop early).

    Returns:
        The :class:`CampaignResult`.

    Raises:
        CampaignMismatch: ``out_dir`` holds a campaign with another configuration.
        ConfigError: Bad worker count or unreachable scheduler.
    """
    scenario = at_robot_speed(scenario)
    t0 = time.perf_counter()
    n_workers = (os.cpu_count() or 1) if workers is None else workers
    if n_workers < 1:
        raise ConfigError(
            f"workers = {workers} is invalid: it must be >= 1", field="workers", value=workers
        )
    store = CampaignStore(out_dir, scenario)
    keys = campaign_keys(scenario)
    done = _finished(store, keys)
    pending = [
        k for k in keys if k not in done or (save_runs and not store.trajectory_path(k).exists())
    ]
    resumed = len(keys) - len(pending)
    if resumed:
        log.info("resuming %s: %d of %d runs already done", out_dir, resumed, len(keys))
    # Longest first (more Newton iterations) for a balanced pool; order never changes results.
    tasks = [
        RunTask(scenario, k, save_runs)
        for k in sorted(pending, key=lambda k: (-k.iterations, k.order()))
    ]
    outputs = (
        run_local(execute_run, tasks, n_workers)
        if scheduler is None
        else run_dask(execute_run, tasks, scheduler, n_workers)
    )
    bar = tqdm(
        total=len(keys),
        initial=resumed,
        disable=not progress,
        unit="run",
        desc=scenario.name,
        dynamic_ncols=True,
    )
    try:
        for output in outputs:
            store.save(output)
            done[output.record.key] = output.record
            bar.update()
            if on_record is not None:
                on_record(output.record)
    finally:
        bar.close()
        close = getattr(outputs, "close", None)
        if close is not None:
            close()  # shuts the pool or cluster down now, also on an interruption
    records = tuple(done[k] for k in keys)
    groups = _write_tables(store, scenario, records)
    wall = time.perf_counter() - t0
    log.info("%s: %d runs (%d executed) in %.1f s", scenario.name, len(records), len(tasks), wall)
    return CampaignResult(Path(out_dir), records, groups, wall, len(tasks), resumed)


def _finished(store: CampaignStore, keys: list[RunKey]) -> dict[RunKey, RunRecord]:
    """The records already in the store that belong to this campaign."""
    done = store.open()
    for stray in set(done) - set(keys):  # only possible if records were copied in by hand
        log.warning("ignoring the record of %s, not part of this campaign", stray.name)
        del done[stray]
    return done


def _write_tables(
    store: CampaignStore, scenario: Scenario, records: tuple[RunRecord, ...]
) -> tuple[GroupSummary, ...]:
    """runs.csv, timings.csv, social.csv, summary.csv/.json and Fig. 5 of every record."""
    groups = tuple(summarise(records))
    store.write("runs.csv", csv_text(RESULT_COLUMNS, (r.row() for r in records)))
    store.write("timings.csv", csv_text(TIMING_COLUMNS, (r.row() for r in records)))
    store.write("social.csv", csv_text(SOCIAL_COLUMNS, (r.row() for r in records)))
    store.write("summary.csv", csv_text(SUMMARY_COLUMNS, (g.row() for g in groups)))
    store.write("summary.json", json.dumps([g.row() for g in groups], indent=1) + "\n")
    store.write("fig5.png", fig5(groups, title=f"{scenario.name}: {len(records)} runs"))
    return groups
