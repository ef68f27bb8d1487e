"""Which QP solvers are installed, by name (no solver is imported until it is asked for).

Kept apart from :mod:`steprot.mpc.solvers` so that settings can check a solver name without
importing the QP types (settings → registry, solvers → qp → settings: no cycle).
"""

from __future__ import annotations

from steprot.errors import ConfigError

DIRECT = ("qpmad", "quadprog")
"""Solvers called directly; both are exact (vertex) active-set methods."""


def available_solvers() -> tuple[str, ...]:
    """Names of the QP solvers installed: the direct ones and those qpsolvers finds."""
    import qpsolvers

    names = set(qpsolvers.available_solvers) - {"pyqpmad"}
    try:
        import pyqpmad  # noqa: F401

        names.add("qpmad")
    except ImportError:  # pragma: no cover - pyqpmad is a dependency
        pass
    return tuple(sorted(names))


def check_solver(name: str) -> None:
    """Reject a solver that is not installed.

    Raises:
        ConfigError: ``name`` is not an installed solver; the message lists those that are.
    """
    installed = available_solvers()
    if name not in installed:
        raise ConfigError(
            f"solver {name!r} is not installed; installed QP solvers: {', '.join(installed)} "
            f"(others can be added with pip, e.g. `pip install qpsolvers[open_source_solvers]`)",
            field="solver",
            value=name,
        )
