"""``steprot report``: the results pages are their data's tables, and cannot drift from it."""

from __future__ import annotations

import csv
import json
import re
import shutil
from pathlib import Path

import pytest

from steprot.analysis.pages import TUNING_SEEDS
from steprot.apps.crowds import crowd_summary
from steprot.apps.report import BEGIN, END
from steprot.cli import main

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "docs" / "results" / "data"


def _report(*args: str | Path) -> int:
    return main(["report", *map(str, args)])


@pytest.fixture
def workspace(tmp_path: Path) -> dict[str, Path]:
    """A copy of the saved outputs, an output folder and a README with a results block."""
    data = tmp_path / "data"
    shutil.copytree(DATA, data)
    readme = tmp_path / "README.md"
    readme.write_text(f"# title\n\n{BEGIN}\nold table\n{END}\n\nafter\n")
    return {"data": data, "out": tmp_path / "results", "readme": readme}


def _args(ws: dict[str, Path]) -> list[str | Path]:
    return ["--data", ws["data"], "--out", ws["out"], "--readme", ws["readme"]]


def _table_rows(text: str) -> dict[str, list[str]]:
    """A markdown page's table rows, by their first cell."""
    rows = {}
    for line in text.splitlines():
        if line.startswith("| ") and not line.startswith("| ---"):
            cells = [c.strip() for c in line.strip("|").split(" | ")]
            rows[cells[0]] = cells[1:]
    return rows


def _walk_tables(ws: dict[str, Path]) -> str:
    """walks.md up to its fallback counts: the pooled and the per-seed rows."""
    return (ws["out"] / "walks.md").read_text().split("## When no QP was feasible")[0]


def _runs(data: Path, seeds: list[int]) -> list[dict]:
    return [r for s in seeds for r in json.loads((data / f"walk_{s}.json").read_text())["runs"]]


def test_committed_pages_match_their_data() -> None:
    readme = ROOT / "README.md"
    assert _report("--data", DATA, "--out", DATA.parent, "--readme", readme, "--check") == 0


def test_pooled_rows_are_the_pooled_numbers(workspace: dict[str, Path]) -> None:
    assert _report(*_args(workspace)) == 0
    seeds = sorted(int(p.stem.split("_")[1]) for p in workspace["data"].glob("walk_*.json"))
    untuned = [s for s in seeds if s not in TUNING_SEEDS]
    assert untuned and set(TUNING_SEEDS) <= set(seeds)
    rows = _table_rows(_walk_tables(workspace))
    for label, group in (("tuning seeds", list(TUNING_SEEDS)), ("untuned seeds", untuned)):
        runs = _runs(workspace["data"], group)
        [row] = [v for k, v in rows.items() if k.startswith(label)]
        s = crowd_summary(runs)
        assert row[0] == f"{s['passed']}/{len(runs)}"
        assert int(row[1]) == s["falls"]
        assert float(row[5]) == pytest.approx(s["median_infeasible_share"], abs=5e-4)
        assert float(row[6]) == pytest.approx(s["median_distance_m"], abs=5e-3)
    [all_row] = [v for k, v in rows.items() if k.startswith("all")]
    assert (
        all_row[0]
        == f"{crowd_summary(_runs(workspace['data'], seeds))['passed']}/{25 * len(seeds)}"
    )
    # The README's block is the pooled table, between its markers, the rest of it untouched.
    readme = workspace["readme"].read_text()
    assert "old table" not in readme and readme.endswith(f"{END}\n\nafter\n")
    assert _table_rows(readme) == {k: v for k, v in rows.items() if not k.startswith("seed ")}


def test_fallback_totals_are_the_summed_counts(workspace: dict[str, Path]) -> None:
    assert _report(*_args(workspace)) == 0
    text = (workspace["out"] / "walks.md").read_text()
    totals = _table_rows(text.split("## When no QP was feasible")[1])
    seeds = sorted(int(p.stem.split("_")[1]) for p in workspace["data"].glob("walk_*.json"))
    runs = _runs(workspace["data"], seeds)
    [row] = [v for k, v in totals.items() if k.startswith("all")]
    assert int(row[0]) == sum(r["stops"] for r in runs)
    assert int(row[2]) == sum(r["relaxed_plans"] for r in runs)
    assert int(row[3]) == sum(r["plans_without_pedestrians"] for r in runs)
    assert int(row[5]) == sum(r["pedestrian_collisions"] for r in runs)
    pedestrians = sum(r["infeasible_causes"].get("pedestrians", 0) for r in runs)
    assert f"pedestrians {pedestrians}" in row[7]


def test_a_fall_shows_in_its_rows(workspace: dict[str, Path]) -> None:
    path = workspace["data"] / f"walk_{TUNING_SEEDS[0]}.json"
    batch = json.loads(path.read_text())
    runs = batch["runs"]
    assert not any(r["fell"] for r in runs)  # the saved walks do not fall: one is made to
    passed = sum(bool(r["passed"]) for r in runs)
    victim = next(r for r in runs if r["passed"])
    victim.update(fell=True, passed=False, outcome="fell")
    path.write_text(json.dumps(batch))
    assert _report(*_args(workspace)) == 0
    rows = _table_rows(_walk_tables(workspace))
    seed_row = rows[f"seed {TUNING_SEEDS[0]}"]
    assert seed_row[:2] == [f"{passed - 1}/{len(runs)}", "1"]
    [tuning] = [v for k, v in rows.items() if k.startswith("tuning seeds")]
    assert tuning[1] == "1"


def test_paper_cells_are_the_campaign_rates(workspace: dict[str, Path]) -> None:
    assert _report(*_args(workspace)) == 0
    lines = (workspace["out"] / "paper.md").read_text().splitlines()
    cells = {
        tuple(c.strip() for c in line.strip("|").split(" | "))[:3]: line.strip("|").split(" | ")
        for line in lines
        if line.startswith("| none |")
    }
    with (workspace["data"] / "scenario_b_summary.csv").open() as f:
        summary = [
            r for r in csv.DictReader(f) if r["method"] == "sqp" and r["navigation"] == "none"
        ]
    assert summary
    for r in summary:
        if float(r["dtheta_deg"]) == 0.0:
            continue
        row = cells[("none", "sqp", f"{float(r['dtheta_deg']):g}°")]
        rates = row[3 + [1, 3, 5].index(int(r["iterations"]))].strip().split(" / ")
        assert float(rates[0]) == pytest.approx(
            100 * float(r["infeasible_iteration_rate"]), rel=1e-2
        )
        assert float(rates[1]) == pytest.approx(100 * float(r["collision_rate"]))
        assert float(rates[2]) == pytest.approx(100 * float(r["failure_rate"]))
        assert float(rates[3]) == pytest.approx(100 * float(r["footprint_overlap_rate"]))


def test_bench_rows_are_the_bench_output(workspace: dict[str, Path]) -> None:
    assert _report(*_args(workspace)) == 0
    bench = json.loads((workspace["data"] / "bench.json").read_text())
    rows = _table_rows((workspace["out"] / "bench.md").read_text())
    assert set(rows) == {"solver", *bench["solvers"]}
    for name, s in bench["solvers"].items():
        cells = rows[name]
        assert float(cells[2]) == pytest.approx(s["iteration_ms_median"], abs=5e-4)
        assert float(cells[3]) == pytest.approx(s["iteration_ms_p95"], abs=5e-4)
        assert int(cells[4]) == s["failures"]


def test_check_names_a_stale_page(workspace: dict[str, Path], capsys) -> None:
    assert _report(*_args(workspace)) == 0
    assert _report(*_args(workspace), "--check") == 0
    path = workspace["data"] / f"walk_{TUNING_SEEDS[1]}.json"
    batch = json.loads(path.read_text())
    batch["runs"] = batch["runs"][:-1]
    path.write_text(json.dumps(batch))
    capsys.readouterr()
    assert _report(*_args(workspace), "--check") == 1
    err = capsys.readouterr().err
    assert str(workspace["out"] / "walks.md") in err and str(workspace["readme"]) in err
    assert "paper.md" not in err
    # --check writes nothing.
    assert _report(*_args(workspace), "--check") == 1


def _corrupt_rate(path: Path) -> None:
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    cells = lines[2].split(",")
    cells[header.index("collision_rate")] = "n/a"
    lines[2] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n")


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        (lambda ws: (ws["data"] / "walk_1.json").write_text("{not json"), "walk_1.json: not valid"),
        (lambda ws: (ws["data"] / "walk_1.json").write_text('{"total": 3}'), "no 'runs' list"),
        (lambda ws: (ws["data"] / "scenario_b_summary.csv").unlink(), "no .*scenario_b_summary"),
        (lambda ws: (ws["data"] / "scenario_b_summary.csv").write_text("a,b\n1,2\n"), "no column"),
        (lambda ws: ws["readme"].write_text("# no block\n"), "no <!-- results:begin -->"),
        (lambda ws: _corrupt_rate(ws["data"] / "scenario_b_summary.csv"), "line 3: collision"),
        (lambda ws: [p.unlink() for p in ws["data"].glob("walk_*.json")], "no walk_S.json"),
        (lambda ws: (ws["data"] / "bench.json").write_text('{"solvers": {}}'), "no 'solvers'"),
    ],
)
def test_bad_input_is_a_one_line_error(workspace: dict[str, Path], damage, message, capsys) -> None:
    damage(workspace)
    assert _report(*_args(workspace)) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and err.startswith("steprot report: error:")
    assert re.search(message, err), err


def test_a_run_missing_a_key_is_named(workspace: dict[str, Path], capsys) -> None:
    path = workspace["data"] / "walk_1.json"
    batch = json.loads(path.read_text())
    del batch["runs"][2]["max_abs_yaw_deg"]
    path.write_text(json.dumps(batch))
    assert _report(*_args(workspace)) == 2
    assert "runs[2] has no 'max_abs_yaw_deg'" in capsys.readouterr().err


def test_the_crowds_page_pools_each_variant_and_names_bad_files(tmp_path: Path) -> None:
    from steprot.analysis import InputError
    from steprot.analysis.pages import social_page
    from steprot.analysis.sources import load_social

    def walk(success: bool, contact: bool, t: float | None) -> dict[str, object]:
        return {
            "success": success,
            "contact": contact,
            "timeout": not success and not contact,
            "fell": False,
            "time_to_goal_s": t,
            "path_length_ratio": 1.1 if t else None,
        }

    runs = [walk(True, False, 22.0), walk(False, True, None), walk(True, False, 26.0)]
    (tmp_path / "social-circle_crossing-orca-7.json").write_text(json.dumps({"runs": runs}))
    (tmp_path / "social-circle_crossing-none.json").write_text('{"time_to_goal_s": 20.0}')
    batches, alone = load_social(tmp_path)
    page = social_page(batches, alone)
    # 2 of 3 succeed (exact interval 9-99 %), 1 contact; median time 24 s = 1.20 x alone.
    assert (
        "| **Talos, ORCA pedestrians who see it** (seeds 7) | 3 | 67 % (9–99) | 33 % (1–91)" in page
    )
    assert "| 0 | 0 | 24.0 | 1.20 | 1.10 |" in page
    (tmp_path / "social-oops.json").write_text("{}")
    with pytest.raises(InputError, match="name it social-SCENE-VARIANT-S.json"):
        load_social(tmp_path)


def test_the_robots_page_sets_the_mpc_alone_beside_the_whole_body(tmp_path: Path) -> None:
    from steprot.analysis import InputError
    from steprot.analysis.pages import robots_page
    from steprot.analysis.sources import load_robots

    def summary(navigation: str, collision_rate: float) -> dict[str, object]:
        return {
            "navigation": navigation,
            "n": 4,
            "collision_rate": collision_rate,
            "infeasible_iteration_rate": 0.1 if navigation == "sampling" else 0.3,
        }

    folder = tmp_path / "robots" / "x"
    folder.mkdir(parents=True)
    shutil.copy(DATA / "walk_7.json", folder / "walk_7.json")  # 25 whole-body walks
    (folder / "reduced_7.json").write_text(
        json.dumps({"summary": [summary("none", 0.75), summary("sampling", 0.25)]})
    )
    body = json.loads((DATA / "walk_7.json").read_text())["runs"]
    free = sum(r["pedestrian_collisions"] == 0 for r in body)
    page = robots_page(load_robots(tmp_path))
    row = _table_rows(page.split("the MPC alone (reduced model)")[1])["seed 7"]
    assert row[0].startswith("3/4 = 75 %") and row[1].startswith("1/4 = 25 %")
    assert row[2] == "0.100" and row[3].startswith(f"{free}/25 = ")
    (folder / "reduced_7.json").write_text(json.dumps({"summary": [summary("none", 0.75)]}))
    with pytest.raises(InputError, match="reduced_7.json: no navigated rows"):
        load_robots(tmp_path)


def test_the_robots_page_pools_the_seed_groups_its_folder_names(tmp_path: Path) -> None:
    from steprot.analysis import InputError
    from steprot.analysis.pages import robots_page
    from steprot.analysis.pool import pooled_row, rates
    from steprot.analysis.sources import load_robots

    folder = tmp_path / "robots" / "x"
    folder.mkdir(parents=True)
    for seed in (1, 7, 2018):
        shutil.copy(DATA / f"walk_{seed}.json", folder / f"walk_{seed}.json")
    groups = folder / "seed_groups.toml"
    groups.write_text('[[group]]\nlabel = "seeds 1 and 7, fresh"\nseeds = [7, 1]\n')
    page = robots_page(load_robots(tmp_path))
    runs = [r for s in (1, 7) for r in json.loads((DATA / f"walk_{s}.json").read_text())["runs"]]
    assert pooled_row("seeds 1 and 7, fresh, 50 walks", runs) in page.split("\n")
    falls = rates(runs)["falls"]
    line = next(s for s in page.split("\n") if s.startswith("*seeds 1 and 7, fresh*: "))
    assert f"falls {falls['count']}/50 = {100 * falls['share']:.1f} %" in line
    groups.write_text('[[group]]\nlabel = "late"\nseeds = [7, 9999]\n')
    with pytest.raises(InputError, match="seed 9999, which has no walk_9999.json"):
        load_robots(tmp_path)
    groups.write_text('[[group]]\nlabel = "late"\nseed = [7]\n')
    with pytest.raises(InputError, match="exactly a label"):
        load_robots(tmp_path)
    groups.write_text("group = [7, 1]\n")
    with pytest.raises(InputError, match="group 1 must hold exactly a label"):
        load_robots(tmp_path)
