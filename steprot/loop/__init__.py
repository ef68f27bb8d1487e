"""The receding-horizon loop, written once for both plants (reduced model and Talos).

:func:`run_loop` drives any :class:`Plant` with the walking MPC: observe, plan, execute the
newest feasible plan (or the last one), advance the plant one MPC period, move the gait
clock, measure the crowd and tell the :class:`Observer` s.
"""

from steprot.loop.execution import Command, Execution
from steprot.loop.loop import Landing, LoopResult, run_loop
from steprot.loop.observers import Observer, Tick
from steprot.loop.plant import Advance, Event, Plant
from steprot.loop.reference import (
    Constant,
    Limited,
    OfTime,
    Reference,
    ReferenceLimits,
    Turning,
    as_reference,
)

__all__ = [
    "Advance",
    "Command",
    "Constant",
    "Event",
    "Execution",
    "Landing",
    "Limited",
    "LoopResult",
    "Observer",
    "OfTime",
    "Plant",
    "Reference",
    "ReferenceLimits",
    "Tick",
    "Turning",
    "as_reference",
    "run_loop",
]
