"""``steprot report``: the results pages, regenerated from the saved outputs beside them.

The tables of ``docs/results/*.md`` and the README's results block are never edited by hand:
they are made (:mod:`steprot.analysis.pages`) from the command outputs kept in
``docs/results/data/``, and each table names the command that produced its input. The inputs
(:mod:`steprot.analysis.sources`):

- ``walk_S.json``: ``steprot walk --crowd all --seed S --json`` (the Talos crowd walks of seed
  ``S``), pooled per seed and over seed groups into ``walks.md`` and the README;
- ``scenario_b_summary.csv``: the ``summary.csv`` of ``steprot experiment scenario_b --out DIR``
  (the paper's campaign), tabulated as in the paper into ``paper.md``;
- ``bench.json`` (optional): ``steprot bench --json``, into ``bench.md``;
- ``envelope_*.json`` (optional): ``steprot envelope --json``, into ``envelope.md``;
- ``pushes_*.json`` (optional): ``steprot pushes --json``, into ``pushes.md``;
- ``social-*.json`` (optional): the goal scenes' crowd walks and the ORCA point robot's
  episodes, into ``crowds.md``.

``--check`` regenerates everything in memory and fails, naming the file, when a page or the
README block differs from what is committed, so the docs cannot drift from their data.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path

from steprot.analysis.pages import (
    bench_page,
    envelope_page,
    paper_page,
    pushes_page,
    readme_block,
    robots_page,
    social_page,
    walks_page,
)
from steprot.analysis.sources import (
    load_campaign,
    load_envelopes,
    load_pushes,
    load_robots,
    load_social,
    load_walks,
    read_bench,
)
from steprot.errors import ConfigError

BEGIN = "<!-- results:begin -->"
END = "<!-- results:end -->"


def with_block(readme: Path, block: str) -> str:
    """The README's text with its results block replaced by ``block``.

    Raises:
        ConfigError: The README is missing or lacks the two markers, in order.
    """
    if not readme.is_file():
        raise ConfigError(f"no {readme}: give the README with --readme")
    text = readme.read_text()
    begin, end = text.find(BEGIN), text.find(END)
    if begin < 0 or end < begin:
        raise ConfigError(f"{readme}: no {BEGIN} … {END} block to rewrite")
    return text[: begin + len(BEGIN)] + block + text[end:]


def generate(data: Path, out: Path, readme: Path | None) -> dict[Path, str]:
    """Every generated file's path and text.

    Raises:
        ConfigError: The data folder or the README is missing, or the README has no results
            block.
        InputError: A data file is missing or malformed.
    """
    if not data.is_dir():
        raise ConfigError(f"no data folder {data}: give it with --data")
    batches = load_walks(data)
    pages: dict[Path, Callable[[], str]] = {
        out / "walks.md": lambda: walks_page(batches),
        out / "paper.md": lambda: paper_page(load_campaign(data / "scenario_b_summary.csv")),
    }
    if (data / "bench.json").exists():
        pages[out / "bench.md"] = lambda: bench_page(read_bench(data / "bench.json"))
    envelopes = load_envelopes(data)
    if envelopes:
        pages[out / "envelope.md"] = lambda: envelope_page(envelopes)
    pushes = load_pushes(data)
    if pushes:
        pages[out / "pushes.md"] = lambda: pushes_page(pushes)
    robots = load_robots(data)
    if robots:
        pages[out / "robots.md"] = lambda: robots_page(robots)
    social, alone = load_social(data)
    if social:
        pages[out / "crowds.md"] = lambda: social_page(social, alone)
    files = {path: make() for path, make in pages.items()}
    if readme is not None:
        files[readme] = with_block(readme, readme_block(batches))
    return files


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``steprot report``."""
    parser.add_argument(
        "--data",
        type=Path,
        default=Path("docs/results/data"),
        help="folder of saved outputs (default: docs/results/data)",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("docs/results"),
        help="folder of the results pages (default: docs/results)",
    )
    parser.add_argument(
        "--readme",
        type=Path,
        default=Path("README.md"),
        help="README whose results block is rewritten (default: README.md); 'none' for none",
    )
    parser.add_argument(
        "--check",
        action="store_true",
        help="write nothing; exit 1 naming each file that differs from what the data makes",
    )


def run(args: argparse.Namespace) -> int:
    """Run ``steprot report``."""
    readme = None if str(args.readme) == "none" else args.readme
    files = generate(args.data, args.out, readme)
    if args.check:
        stale = [p for p, text in files.items() if not p.is_file() or p.read_text() != text]
        for path in stale:
            print(
                f"steprot report: {path} differs from what {args.data} makes; run `steprot report`",
                file=sys.stderr,
            )
        return 1 if stale else 0
    for path, text in files.items():
        path.parent.mkdir(parents=True, exist_ok=True)
        if not path.is_file() or path.read_text() != text:
            path.write_text(text)
            print(f"wrote {path}")
    return 0
