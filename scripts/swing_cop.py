"""The swing leg's CoP shift of logged walks: κ of the swing feed-forward, per axis.

In single support the contact CoP of a legged robot is the pendulum CoP of its CoM,
``c − c̈/ω²``, plus what the swing leg's angular momentum adds, which grows with the swing
foot's planar acceleration ``a``: ``p_contact − (c − c̈/ω²) ≈ κ a``. ``swing_compensation``
(docs/wholebody.md, item 7) cancels ``κ a`` with a CoM offset. For each axis of the world
frame this fits ``κ`` and an offset by least squares over every single-support IK step of
the given walk logs (``steprot walk ... --log RUN.npz``): the loaded sole carries at least
99 % of the normal force and the other sole is at least 5 mm higher. The CoM acceleration
and the swing sole's acceleration are central differences of the logged CoM velocity and
sole positions, each smoothed over five IK steps. ω comes from the robot profile's ``h``::

    for c in 0 1 2 3 4 5; do steprot walk --robot g1 --seed 2018 --crowd $c --log g1-$c.npz; done
    python scripts/swing_cop.py --robot g1 g1-*.npz

docs/decisions.md ("G1", the swing feed-forward) quotes it.
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

from steprot.scenario import load_robot_profile

GRAVITY = 9.81
SMOOTHING = 5
"""IK steps of the moving average on the differentiated signals."""


def _smooth(x: np.ndarray) -> np.ndarray:
    """A centred moving average of ``x`` (T, ...) along time."""
    kernel = np.ones(SMOOTHING) / SMOOTHING
    return np.apply_along_axis(lambda v: np.convolve(v, kernel, mode="same"), 0, x)


def single_support_samples(
    log: np.lib.npyio.NpzFile, omega: float
) -> tuple[np.ndarray, np.ndarray]:
    """The swing sole's acceleration (K, 2) and the CoP's excess over the pendulum's (K, 2).

    Args:
        log: A whole-body walk log.
        omega: The pendulum's ω = √(g/h) [1/s].
    """
    t, feet, force, cop = log["t"], log["feet"], log["sole_force"], log["sole_cop"]
    dt = float(np.median(np.diff(t)))
    c_ddot = _smooth(np.gradient(_smooth(log["com_velocity"]), dt, axis=0))  # (T, 2)
    p_pendulum = log["com"][:, :2] - c_ddot / omega**2  # (T, 2)
    a_feet = np.stack(  # (T, 2 sides, 2)
        [
            _smooth(np.gradient(np.gradient(_smooth(feet[:, s, :2]), dt, axis=0), dt, axis=0))
            for s in (0, 1)
        ],
        axis=1,
    )
    total = force.sum(axis=1)
    accelerations, excesses = [], []
    for i in range(SMOOTHING, len(t) - SMOOTHING):  # the ends' differences are one-sided
        for stance, swing in ((0, 1), (1, 0)):
            loaded = total[i] > 1.0 and force[i, stance] > 0.99 * total[i]
            lifted = feet[i, swing, 2] > feet[i, stance, 2] + 0.005
            if not (loaded and lifted and np.all(np.isfinite(cop[i, stance]))):
                continue
            yaw = feet[i, stance, 3]
            R_world_sole = np.array(
                [[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]]
            )
            p_contact = feet[i, stance, :2] + R_world_sole @ cop[i, stance]
            accelerations.append(a_feet[i, swing])
            excesses.append(p_contact - p_pendulum[i])
    return np.array(accelerations).reshape(-1, 2), np.array(excesses).reshape(-1, 2)


def fit(a: np.ndarray, excess: np.ndarray) -> tuple[float, float, float]:
    """``excess ≈ κ a + offset`` on one axis: ``(κ [s²], offset [m], R²)``."""
    A = np.stack([a, np.ones_like(a)], axis=1)
    (kappa, offset), *_ = np.linalg.lstsq(A, excess, rcond=None)
    residual = excess - A @ np.array([kappa, offset])
    r2 = 1.0 - float(np.sum(residual**2)) / float(np.sum((excess - excess.mean()) ** 2))
    return float(kappa), float(offset), r2


def main(argv: list[str] | None = None) -> int:
    """Print κ, the offset and R² per axis over the given logs."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("logs", nargs="+", help="walk logs (steprot walk --log RUN.npz)")
    parser.add_argument("--robot", default="talos", help="the robot folder whose h sets ω")
    args = parser.parse_args(argv)
    omega = math.sqrt(GRAVITY / float(load_robot_profile(args.robot)["com_height"]))
    samples = [single_support_samples(np.load(path), omega) for path in args.logs]
    a = np.concatenate([s[0] for s in samples])
    excess = np.concatenate([s[1] for s in samples])
    print(f"{len(a)} single-support IK steps in {len(args.logs)} logs, ω = {omega:.2f} 1/s")
    print("| axis | κ [mm/(m/s²)] | offset [mm] | R² | swing acceleration p95 [m/s²] |")
    print("| --- | --- | --- | --- | --- |")
    for axis, name in enumerate("xy"):
        kappa, offset, r2 = fit(a[:, axis], excess[:, axis])
        p95 = float(np.percentile(np.abs(a[:, axis]), 95))
        print(f"| {name} | {kappa * 1e3:.2f} | {offset * 1e3:.1f} | {r2:.2f} | {p95:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
