"""The campaign's output directory: atomic files, one record per finished run, resume.

Layout of ``OUT/``::

    manifest.json          resolved scenario, seed, steprot version, git revision (at creation)
    runs/<run>.json        one record per finished run (the unit of resume)
    trajectories/<run>.npz saved runs (``--save-runs``), see steprot.campaign.trajectory
    runs.csv               per-run results      } deterministic: byte-identical for the same
    summary.csv            per (method, Δθ, I)  } scenario and seed, whatever the workers
    timings.csv            per-run iteration times and wall time (measurements)
    social.csv             per-run social-navigation figures (success, body contact, ...)
    fig5.png, fig4.png     figures

Every file is written to a hidden temporary file in the same directory, flushed, fsynced and
renamed over its target (``os.replace`` is atomic on POSIX), so an interrupted campaign leaves
complete files or none; leftover temporaries are removed when the directory is opened again.
A run's trajectory is written before its record: a record means the run is complete.
"""

from __future__ import annotations

import json
import logging
import os
import platform
import subprocess
import tempfile
from collections.abc import Iterable
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np

from steprot import __version__
from steprot.campaign.execute import RunOutput
from steprot.campaign.records import RunKey, RunRecord, format_value
from steprot.errors import ConfigError
from steprot.scenario import Scenario, scenario_from_mapping

log = logging.getLogger(__name__)

MANIFEST_FORMAT = "steprot-campaign/1"
_TMP_PREFIX = ".tmp-"


class CampaignMismatch(ConfigError):
    """An output directory holds a campaign made with another configuration."""


def atomic_write(path: Path, data: bytes | str) -> None:
    """Write a file so that it is either absent, its old self or completely the new content.

    Args:
        path: Target file.
        data: Content (text is UTF-8 encoded).
    """
    payload = data.encode() if isinstance(data, str) else data
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f"{_TMP_PREFIX}{path.name}.")
    try:
        os.fchmod(fd, 0o644)  # mkstemp makes 0600 files: results are for everyone to read
        with os.fdopen(fd, "wb") as f:
            f.write(payload)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    dir_fd = os.open(path.parent, os.O_RDONLY)
    try:  # make the rename itself durable
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)


def provenance() -> dict[str, Any]:
    """Provenance: steprot version, git revision (with a dirty flag), Python and numpy."""
    info: dict[str, Any] = {
        "steprot_version": __version__,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "git_revision": "unknown",
        "git_dirty": None,
    }
    # The revision of the source tree the package runs from, if it runs from a git clone
    # (editable install); an installed wheel has none.
    source = Path(__file__).resolve().parents[2]
    if not (source / ".git").exists():
        return info
    try:
        rev = subprocess.run(
            ["git", "-C", str(source), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
            timeout=10,
        )
        status = subprocess.run(
            ["git", "-C", str(source), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            check=True,
            timeout=10,
        )
        info["git_revision"] = rev.stdout.strip()
        info["git_dirty"] = bool(status.stdout.strip())
    except (OSError, subprocess.SubprocessError):
        log.info("no git revision available for %s", source)
    return info


def _differences(a: Any, b: Any, prefix: str = "", defaults: Any = None) -> list[str]:
    """Where config ``a`` (now) differs from ``b`` (the directory's), as messages.

    A key ``b`` lacks is a setting added since the directory was made: the code then behaved
    as its default (``defaults``, the same path of a default scenario), which ``a`` must hold.
    """
    if isinstance(a, dict) and isinstance(b, dict):
        out: list[str] = []
        known = defaults if isinstance(defaults, dict) else {}
        for k in sorted(set(a) | set(b)):
            name = f"{prefix}.{k}" if prefix else k
            if k not in b and k in known:
                out += _differences(a.get(k), known[k], name, known[k])
            else:
                out += _differences(a.get(k), b.get(k), name, known.get(k))
        return out
    return [] if a == b else [f"{prefix}: {b!r} in the directory, {a!r} now"]


class CampaignStore:
    """The output directory of one campaign.

    Args:
        out_dir: Directory (created if needed).
        scenario: The campaign's resolved scenario; an existing directory must hold the same.
    """

    def __init__(self, out_dir: Path, scenario: Scenario):
        self.out_dir = Path(out_dir)
        self.scenario = scenario
        self.runs_dir = self.out_dir / "runs"
        self.trajectories_dir = self.out_dir / "trajectories"
        self.manifest_path = self.out_dir / "manifest.json"

    def open(self) -> dict[RunKey, RunRecord]:
        """Create or reopen the directory and return the runs already finished.

        Raises:
            CampaignMismatch: The directory was made with another scenario or seed.
        """
        self.runs_dir.mkdir(parents=True, exist_ok=True)
        self.trajectories_dir.mkdir(exist_ok=True)
        for folder in (self.out_dir, self.runs_dir, self.trajectories_dir):
            for stale in folder.glob(f"{_TMP_PREFIX}*"):
                log.info("removing the leftover temporary file %s", stale)
                stale.unlink(missing_ok=True)
        config = json.loads(json.dumps(self.scenario.to_dict()))
        here = provenance()
        if self.manifest_path.exists():
            manifest = json.loads(self.manifest_path.read_text())
            defaults = json.loads(json.dumps(scenario_from_mapping({}).to_dict()))
            diffs = _differences(config, manifest.get("config"), defaults=defaults)
            if diffs:
                raise CampaignMismatch(
                    f"{self.out_dir} holds a campaign made with another configuration ("
                    f"{'; '.join(diffs[:5])}{'; ...' if len(diffs) > 5 else ''}); resume only "
                    f"with the same scenario, --seed and --crowds, or choose a new --out",
                    field="out",
                    value=str(self.out_dir),
                )
            if manifest.get("git_revision") != here["git_revision"]:
                log.warning(
                    "resuming %s made at git revision %s with revision %s",
                    self.out_dir,
                    manifest.get("git_revision"),
                    here["git_revision"],
                )
        else:
            manifest = {
                "format": MANIFEST_FORMAT,
                "config": config,
                "seed": self.scenario.seed,
                **here,
                "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
            }
            atomic_write(self.manifest_path, json.dumps(manifest, indent=2) + "\n")
        return self._finished()

    def _finished(self) -> dict[RunKey, RunRecord]:
        done: dict[RunKey, RunRecord] = {}
        for path in sorted(self.runs_dir.glob("*.json")):
            try:
                record = RunRecord.from_json(path.read_text())
            except (ConfigError, OSError) as e:  # never written by us: redo the run
                log.warning("ignoring %s: %s", path, e)
                continue
            done[record.key] = record
        return done

    def trajectory_path(self, key: RunKey) -> Path:
        """Where a run's saved trajectory goes."""
        return self.trajectories_dir / f"{key.name}.npz"

    def save(self, output: RunOutput) -> None:
        """Store a finished run (its trajectory first, then its record)."""
        key = output.record.key
        if output.trajectory is not None:
            atomic_write(self.trajectory_path(key), output.trajectory.to_bytes())
        atomic_write(self.runs_dir / f"{key.name}.json", output.record.to_json() + "\n")

    def write(self, name: str, data: bytes | str) -> Path:
        """Atomically write a result file at the top of the directory."""
        path = self.out_dir / name
        atomic_write(path, data)
        return path


def csv_text(columns: Iterable[str], rows: Iterable[dict[str, Any]]) -> str:
    """A CSV table, cells formatted by :func:`~steprot.campaign.records.format_value`."""
    cols = list(columns)
    lines = [",".join(cols)]
    for row in rows:
        cells = []
        for c in cols:
            text = format_value(row[c])
            if any(ch in text for ch in ',"\n'):
                text = '"' + text.replace('"', '""') + '"'
            cells.append(text)
        lines.append(",".join(cells))
    return "\n".join(lines) + "\n"
