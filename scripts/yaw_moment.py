"""The free yaw moment on the stance sole of logged walks (what the waist's counter-rotation cuts).

For each walk log (``steprot walk ... --log RUN.npz``) the robot's yaw angular momentum about
its CoM, ``L_z``, is rebuilt from the logged ``qpos`` (velocities by central differences,
MuJoCo's ``mj_subtreeVel``), and the free moment on the stance sole is
``dL_z/dt + [(c − p) × M c̈]_z``, ``p`` the loaded sole, ``c`` the CoM. Over the walk from
2 s to 0.5 s before its end it prints the spread of ``L_z``, the rms of ``dL_z/dt``, and the
rms and 99th percentile of the free moment, one row per log::

    steprot walk --seed 10713 --crowd 6 --log on.npz
    python scripts/yaw_moment.py on.npz off.npz    # off.npz: the same walk, [counter_yaw] gain = 0

docs/wholebody.md, item 8, and docs/decisions.md quote it.
"""

from __future__ import annotations

import argparse
import sys

import mujoco
import numpy as np

from steprot.plants.mujoco.robot import load_robot


def free_moment(model: mujoco.MjModel, root: int, log: np.lib.npyio.NpzFile) -> dict[str, float]:
    """The yaw momentum's spread and the stance sole's free moment of one walk log.

    Args:
        model: The robot's model (no floor needed).
        root: The robot's base body, whose subtree is the whole robot.
        log: The walk log.
    """
    data = mujoco.MjData(model)
    t, qpos = log["t"], log["qpos"]
    dt = float(np.diff(t).mean())
    momentum, com = np.zeros(len(t)), np.zeros((len(t), 3))
    for i in range(len(t)):
        data.qpos[:] = qpos[i]
        data.qvel[:] = 0.0
        if 0 < i < len(t) - 1:
            mujoco.mj_differentiatePos(model, data.qvel, 2.0 * dt, qpos[i - 1], qpos[i + 1])
        mujoco.mj_forward(model, data)
        mujoco.mj_subtreeVel(model, data)
        momentum[i] = data.subtree_angmom[root][2]
        com[i] = data.subtree_com[root]
    mass = float(model.body_subtreemass[root])
    rate = np.gradient(momentum, t)
    acceleration = np.gradient(np.gradient(com[:, :2], t, axis=0), t, axis=0)
    stance = np.argmax(log["sole_force"], axis=1)
    r = com[:, :2] - log["feet"][np.arange(len(t)), stance, :2]
    moment = rate + mass * (r[:, 0] * acceleration[:, 1] - r[:, 1] * acceleration[:, 0])
    walking = (t > 2.0) & (t < t[-1] - 0.5)
    return {
        "momentum_std": float(momentum[walking].std()),
        "rate_rms": float(np.sqrt((rate[walking] ** 2).mean())),
        "moment_rms": float(np.sqrt((moment[walking] ** 2).mean())),
        "moment_p99": float(np.percentile(np.abs(moment[walking]), 99)),
    }


def main(argv: list[str] | None = None) -> int:
    """Print one row per walk log."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("logs", nargs="+", metavar="RUN.npz", help="walk logs of steprot walk --log")
    p.add_argument("--robot", default="talos", help="the robot of the logs (default: talos)")
    args = p.parse_args(argv)
    robot = load_robot(args.robot)
    model = robot.load_model()
    root = model.body(robot.names.base_body).id
    print("| log | L_z spread [kg·m²/s] | dL_z/dt rms [N·m] | free moment rms [N·m] | p99 [N·m] |")
    print("| --- | --- | --- | --- | --- |")
    for path in args.logs:
        with np.load(path, allow_pickle=False) as log:
            row = free_moment(model, root, log)
        print(
            f"| {path} | {row['momentum_std']:.2f} | {row['rate_rms']:.1f} | "
            f"{row['moment_rms']:.1f} | {row['moment_p99']:.1f} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
