"""A simulated robot that is not the one the controller models: payload, masses, friction.

A :class:`ModelError` (a scenario's ``[model_error]`` table) changes the MuJoCo model only;
the MPC and the IK keep the nominal robot. :func:`model_error_applied` changes a compiled
model in place for one walk and restores it afterwards (worlds are cached between walks),
calling ``mj_setConst`` on a scratch ``MjData`` so that subtree masses follow.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from steprot.config import check, setting
from steprot.errors import ConfigError
from steprot.plants.mujoco.robot import RobotModel
from steprot.plants.mujoco.world import FLOOR_GEOM


@dataclass(frozen=True)
class ModelError:
    """How the simulated robot differs from the modelled one.

    Attributes:
        payload_kg: A point mass added to the payload body [kg] (negative: removed, less
            than the body's own mass).
        payload_offset_m: Where, in the payload body's frame [m].
        mass_scale: Every robot body's mass and inertia scaled by this (dimensionless).
        friction: Sliding friction of the floor and the soles (``None``: the model's, 1).
    """

    payload_kg: float = setting(0.0, unit="kg")
    payload_offset_m: tuple[float, float, float] = setting((0.0, 0.0, 0.0), unit="m")
    mass_scale: float = setting(1.0, low=0.0, strict=True)
    friction: float | None = setting(None, low=0.0, strict=True)

    def __post_init__(self) -> None:
        check(self)
        object.__setattr__(self, "payload_offset_m", tuple(float(v) for v in self.payload_offset_m))

    @property
    def nominal(self) -> bool:
        """Whether the model is left as it is."""
        return self.payload_kg == 0.0 and self.mass_scale == 1.0 and self.friction is None

    def to_json(self, body: str) -> dict[str, Any]:
        """The model error as ``--json`` echoes it."""
        return {
            "payload_kg": self.payload_kg,
            "payload_body": body,
            "payload_offset_m": list(self.payload_offset_m),
            "mass_scale": self.mass_scale,
            "friction": self.friction,
        }


def check_payload(model: mujoco.MjModel, error: ModelError, body: str) -> None:
    """Reject a payload body that is not the model's, or a negative payload it cannot lose.

    Raises:
        ConfigError: Naming ``model_error.payload_kg`` (or the body).
    """
    try:
        b = model.body(body).id
    except KeyError as e:
        raise ConfigError(
            f"payload body {body!r} is not a body of the robot model", field="payload_body"
        ) from e
    mass = float(model.body_mass[b]) * error.mass_scale
    if error.payload_kg <= -mass:
        raise ConfigError(
            f"model_error.payload_kg = {error.payload_kg:g} is invalid: {body} weighs "
            f"{mass:.3g} kg, a negative payload must be lighter (> {-mass:.3g})",
            field="model_error.payload_kg",
            value=error.payload_kg,
        )


def _robot_bodies(model: mujoco.MjModel, base: int) -> np.ndarray:
    ids = [b for b in range(model.nbody) if _is_below(model, b, base)]
    return np.array(ids, dtype=int)


def _is_below(model: mujoco.MjModel, body: int, root: int) -> bool:
    while body > 0:
        if body == root:
            return True
        body = int(model.body_parentid[body])
    return False


def _add_point_mass(model: mujoco.MjModel, b: int, mass: float, p_body: np.ndarray) -> None:
    """Body ``b`` with a point mass at ``p_body`` (its frame): mass, CoM, inertia, axes."""
    m0, c0 = float(model.body_mass[b]), model.body_ipos[b].copy()
    R = np.empty(9)
    mujoco.mju_quat2Mat(R, model.body_iquat[b])
    R3 = R.reshape(3, 3)
    inertia = R3 @ np.diag(model.body_inertia[b]) @ R3.T  # about c0, body axes
    m1 = m0 + mass
    c1 = (m0 * c0 + mass * p_body) / m1
    for m, d in ((m0, c0 - c1), (mass, p_body - c1)):
        inertia = inertia + m * (float(d @ d) * np.eye(3) - np.outer(d, d))
    values, axes = np.linalg.eigh(inertia)
    if np.linalg.det(axes) < 0.0:
        axes[:, 0] = -axes[:, 0]
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, axes.flatten())
    model.body_mass[b], model.body_ipos[b] = m1, c1
    model.body_inertia[b], model.body_iquat[b] = np.maximum(values, 1e-9), quat


@contextmanager
def model_error_applied(
    model: mujoco.MjModel, error: ModelError, robot: RobotModel
) -> Iterator[float]:
    """The model changed by ``error`` while the context lasts, restored on leaving it.

    Args:
        model: A compiled world model (changed in place).
        error: The changes.
        robot: The robot in it (its base, payload body and soles).

    Yields:
        The robot's simulated mass [kg] (``body_subtreemass`` of the base).

    Raises:
        ConfigError: A bad payload body or payload (:func:`check_payload`).
    """
    base, body = model.body(robot.names.base_body).id, robot.names.payload_body
    if error.nominal:
        yield float(model.body_subtreemass[base])
        return
    check_payload(model, error, body)
    saved = {
        name: getattr(model, name).copy()
        for name in ("body_mass", "body_ipos", "body_iquat", "body_inertia", "geom_friction")
    }
    scratch = mujoco.MjData(model)
    try:
        bodies = _robot_bodies(model, base)
        model.body_mass[bodies] *= error.mass_scale
        model.body_inertia[bodies] *= error.mass_scale
        if error.payload_kg != 0.0:
            p = np.asarray(error.payload_offset_m, dtype=float)
            _add_point_mass(model, model.body(body).id, error.payload_kg, p)
        if error.friction is not None:
            for name in (FLOOR_GEOM, *robot.sole_geoms.values()):
                model.geom_friction[model.geom(name).id, 0] = error.friction
        mujoco.mj_setConst(model, scratch)
        if not math.isfinite(float(model.body_subtreemass[base])):  # pragma: no cover
            raise ConfigError("the model error gives a robot of no finite mass")
        yield float(model.body_subtreemass[base])
    finally:
        for name, value in saved.items():
            getattr(model, name)[:] = value
        mujoco.mj_setConst(model, scratch)
