"""The ankle torque limiter keeps a loaded sole flat (steprot/wholebody/ankle.py)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from steprot.errors import ConfigError
from steprot.sim import talos
from steprot.sim.world import World, build_world
from steprot.wholebody.ankle import AnkleTorqueLimit
from steprot.wholebody.settings import TrackingSettings

PITCH = ("leg_left_5", "leg_right_5")


@pytest.fixture(scope="module")
def world() -> World:
    """A world of its own: the limiter writes the model's force ranges."""
    return build_world(0)


def _largest_sole_tilt(world: World, limiter: AnkleTorqueLimit | None, offset: float) -> float:
    """Largest tilt [deg] of either sole while both ankle pitch servos are offset.

    Talos stands on its keyframe servo targets for 0.3 s, then both ankle pitch targets move
    by ``offset`` [rad] for 0.4 s: with a 30 kN·m/rad servo that asks for far more torque than
    the soles can transmit (0.05 rad: 1500 N·m against ≈ 50 N·m).
    """
    model, data = world.model, world.data
    world.reset()
    key = model.key(talos.STAND_KEYFRAME)
    data.ctrl[:] = key.ctrl
    ids = [model.actuator(name).id for name in PITCH]
    soles = list(talos.sole_geom_ids(model).values())
    tilt = 0.0
    for i in range(int(round(0.7 / model.opt.timestep))):
        if i * model.opt.timestep >= 0.3:
            data.ctrl[ids] = key.ctrl[ids] + offset
        mujoco.mj_step(model, data)
        if limiter is not None:
            limiter.update(data)
        for g in soles:
            up = data.geom_xmat[g].reshape(3, 3)[2, 2]
            tilt = max(tilt, float(np.degrees(np.arccos(min(1.0, up)))))
    return tilt


@pytest.mark.parametrize("offset", [0.05, -0.05])
def test_limited_ankles_keep_the_soles_flat(world: World, offset: float) -> None:
    # Measured: 2.3° / 2.7° of tilt without the limiter (the soles roll onto toe or heel),
    # 0.2° with it (the body leans over flat feet instead).
    free = _largest_sole_tilt(world, None, offset)
    limited = _largest_sole_tilt(world, AnkleTorqueLimit(world, 0.01), offset)
    assert free > 1.5
    assert limited < 0.5


def test_limits_follow_the_load_and_reset_restores_them(world: World) -> None:
    model, data = world.model, world.data
    world.reset()
    data.ctrl[:] = model.key(talos.STAND_KEYFRAME).ctrl
    limiter = AnkleTorqueLimit(world, 0.01)
    for _ in range(250):
        mujoco.mj_step(model, data)
        limiter.update(data)
    own = world.forcerange
    widths = 0.0
    for name in PITCH:
        a = model.actuator(name).id
        lo, hi = model.actuator_forcerange[a]
        # Standing on both feet (≈ 440 N each): heel and toe limits of some 40 N·m, inside
        # the actuator's own ±160 N·m.
        assert own[a, 0] < lo < 0.0 < hi < own[a, 1]
        widths += hi - lo
    # Each range is F_z times the inset sole's length; at rest the two F_z carry the weight.
    sole = talos.sole_geom_ids(model)[talos.SIDES[0]]
    length = 2.0 * model.geom_size[sole, 0] - 2.0 * 0.01
    weight = -model.opt.gravity[2] * model.body_subtreemass[0]
    assert widths == pytest.approx(length * weight, rel=0.03)
    world.reset()
    np.testing.assert_array_equal(model.actuator_forcerange, own)


@pytest.mark.parametrize("margin", [-0.01, 0.06, float("nan")])
def test_margin_out_of_range_is_rejected(world: World, margin: float) -> None:
    with pytest.raises(ConfigError, match="ankle_cop_margin"):
        AnkleTorqueLimit(world, margin)
    with pytest.raises(ConfigError, match="ankle_cop_margin"):
        TrackingSettings(ankle_cop_margin=margin)
