"""Exceptions raised by steprot.

Every error derives from :class:`SteprotError`; messages say what was wrong, what was
expected and how to fix it.
"""

from __future__ import annotations

import math


class SteprotError(Exception):
    """Base class of every steprot error."""


class ConfigError(SteprotError, ValueError):
    """A setting, scenario key or command-line value is invalid.

    Attributes:
        field: Name of the offending field or key, when there is one.
        value: The rejected value.
    """

    def __init__(self, message: str, *, field: str | None = None, value: object = None):
        super().__init__(message)
        self.field = field
        self.value = value


def is_finite_number(value: object) -> bool:
    """A finite int or float, not a bool (TOML's ``true`` is not a number here)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def require_number(
    owner: str, name: str, value: object, *, low: float | None = None, strict: bool = False
) -> None:
    """Raise a :class:`ConfigError` unless ``owner.name`` is a finite number (above ``low``).

    The message reads ``Owner.name = value is invalid: it must be a finite number > 0``
    (``>=`` unless ``strict``; no bound when ``low`` is ``None``).
    """
    ok = is_finite_number(value) and (
        low is None or (value > low if strict else value >= low)  # type: ignore[operator]
    )
    if not ok:
        bound = "" if low is None else f" {'>' if strict else '>='} {low:g}"
        raise ConfigError(
            f"{owner}.{name} = {value!r} is invalid: it must be a finite number{bound}",
            field=name,
            value=value,
        )


class SolverError(SteprotError):
    """A QP solver could not be used (not installed, crashed in an unexpected way)."""


class FrameNotFound(SteprotError, KeyError):
    """A named frame, body or joint does not exist in a robot model."""

    def __str__(self) -> str:  # KeyError would wrap the message in quotes
        return str(self.args[0]) if self.args else ""
