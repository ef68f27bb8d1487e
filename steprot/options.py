"""Command-line values, checked where they are parsed.

A bad value is one line naming the option, the value and what is allowed
(``steprot walk: error: argument --duration: -3 is invalid: expected a number > 0 [s]``).
Each factory returns an ``argparse`` ``type=`` function.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any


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


def unwritable(path: str | Path, *, folder: bool = False) -> str | None:
    """Why a command could not write ``path``, or ``None`` when it can.

    Checked before a command starts, so that a walk or a campaign is not run for nothing.
    A file's folder must exist and take a new file (tried: permissions alone say nothing
    for root or a read-only mount); a ``folder`` is created with its parents when missing, so
    the closest existing one must.

    Args:
        path: The file, or the folder with ``folder``.
        folder: ``path`` is a folder the command creates if missing.

    Returns:
        The reason in a few words (``the folder /x does not exist``), or ``None``.
    """
    path = Path(path)
    if folder:
        if path.exists() and not path.is_dir():
            return "it is a file; give a folder (it is created if missing)"
        parent = path
        while not parent.exists() and parent != parent.parent:
            parent = parent.parent
    else:
        if path.is_dir():
            return "it is a folder, not a file"
        parent = path.parent
        if not parent.exists():
            return f"the folder {parent} does not exist"
    if not parent.is_dir():
        return f"{parent} is not a folder"
    if path.is_file() and not os.access(path, os.W_OK):
        return "the file is read-only"
    try:
        with tempfile.TemporaryFile(dir=parent):
            pass
    except OSError as e:
        return f"the folder {parent} is not writable ({e.strerror})"
    return None


def output_file(text: str) -> str:
    """An ``argparse`` ``type=``: a file path the command can write (see :func:`unwritable`)."""
    reason = unwritable(text)
    if reason is not None:
        raise argparse.ArgumentTypeError(f"{text} cannot be written: {reason}")
    return text


def output_folder(text: str) -> Path:
    """An ``argparse`` ``type=``: a folder the command can create or write into."""
    reason = unwritable(text, folder=True)
    if reason is not None:
        raise argparse.ArgumentTypeError(f"{text} cannot be written: {reason}")
    return Path(text)


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (no usage block), exit status 2.

    A value that starts with a minus sign and a digit is a value, not an option, whatever
    follows: ``--noise -0.1,0.02`` and ``--push -1:0:0.3`` reach their flag's check (argparse
    alone takes only plain negative numbers so, and reports the others as a missing value).
    No option of steprot's looks like a negative number, so none is shadowed.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"^-\.?\d")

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
