"""Command-line values, checked where they are parsed.

A bad value is one line naming the option, the value and what is allowed
(``steprot walk: error: argument --duration: -3 is invalid: expected a number > 0 [s]``).
Each factory returns an ``argparse`` ``type=`` function.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable


def number(
    *, low: float | None = None, high: float | None = None, strict: bool = False, unit: str = ""
) -> Callable[[str], float]:
    """A finite float in ``[low, high]`` (``(low, high]`` when ``strict``)."""
    allowed = _range_text("a number", low, high, strict, unit)

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is invalid: expected {allowed}") from None
        below = low is not None and (value <= low if strict else value < low)
        if not math.isfinite(value) or below or (high is not None and value > high):
            raise argparse.ArgumentTypeError(f"{text} is invalid: expected {allowed}")
        return value

    return parse


def integer(*, low: int | None = None, high: int | None = None) -> Callable[[str], int]:
    """An integer in ``[low, high]``."""
    allowed = _range_text("an integer", low, high, False, "")

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is invalid: expected {allowed}") from None
        if (low is not None and value < low) or (high is not None and value > high):
            raise argparse.ArgumentTypeError(f"{text} is invalid: expected {allowed}")
        return value

    return parse


def _range_text(kind: str, low: float | None, high: float | None, strict: bool, unit: str) -> str:
    parts = []
    if low is not None:
        parts.append(f"{'>' if strict else '>='} {low:g}")
    if high is not None:
        parts.append(f"<= {high:g}")
    text = kind + (" " + " and ".join(parts) if parts else "")
    return text + (f" [{unit}]" if unit else "")


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (no usage block), exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        """Print ``prog: error: message`` and exit 2."""
        self.exit(2, f"{self.prog}: error: {message}\n")


def add_parallel_arguments(parser: argparse.ArgumentParser, *, what: str) -> None:
    """``--workers``, ``--scheduler`` and ``--quiet``: how a batch of ``what`` runs.

    Shared by the commands that run batches on the campaign's executors (processes or Dask).
    """
    parser.add_argument(
        "--workers",
        type=integer(low=1),
        default=None,
        metavar="W",
        help=f"processes running {what} in parallel (default: every core)",
    )
    parser.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDR",
        help=f"run {what} on Dask: 'local' starts a LocalCluster of W workers, "
        "tcp://HOST:PORT joins a running scheduler (needs steprot[cluster])",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
