"""Inequality rows of the walking QP: safe linear constraints, or the SQP's linearisations.

The CoP (6)/(8), CoM (10)/(11) and capture-point (15)/(16) constraints all bound a point
``q`` relative to a footstep ``s_j`` in a frame rotated by an angle ``a``::

    x_lo <= u(a)ᵀ (q - s_j) <= x_hi,   y_lo <= v(a)ᵀ (q - s_j) <= y_hi,

with ``u = (cos a, sin a)``, ``v = (-sin a, cos a)``. Which points, steps and bounds occur
depends only on the step phase and the support side, so it is laid out once in a
:class:`RectTemplate`; a build fills in the angles and the state. The safe method imposes
every free step's rows at both ends of its rotation interval with the reduced sizes and no
yaw column. The SQP imposes the original sizes at the iterate's yaw ``θ*`` and linearises in
the yaw: ``u(θ)ᵀ r ≈ u(θ*)ᵀ r + (v(θ*)ᵀ r*) (θ - θ*)`` and
``v(θ)ᵀ r ≈ v(θ*)ᵀ r - (u(θ*)ᵀ r*) (θ - θ*)``, ``r* = q* - s*_j`` at the iterate.
The fixed support foot's yaw is known, so its rows are exact in both methods.
"""

from __future__ import annotations

import numpy as np

from steprot.mpc.layout import Iterate, Layout, Support
from steprot.mpc.model import Prediction
from steprot.mpc.schedule import step_of_sample
from steprot.mpc.settings import MPCSettings

FAMILIES = ("cop", "com", "capture")


class RectTemplate:
    """The (point, footstep, angle) pairs of the rotated-rectangle rows for one phase.

    Each pair gives four rows: ``+x``, ``+y``, ``-x``, ``-y`` (in that block order).

    Attributes:
        jerk_rows: (P, N) map from an axis' jerks to the point of each pair.
        state_rows: (P, 3) map from an axis' initial state to the point.
        step: (P,) footstep index of each pair (0 = fixed support).
        slot: (P,) index of the pair's angle in the build's angle vector.
        x_hi, y_lo, y_hi: (P,) bounds (``x_lo = -x_hi``).
        family_rows: Pair range of each family.
    """

    def __init__(
        self,
        settings: MPCSettings,
        pred: Prediction,
        phase: int,
        support_side: int,
    ):
        st, r = settings, settings.robot
        n, j = st.horizon, st.free_steps
        safe = st.method == "safe"
        self.n_ends = 2 if safe and st.dtheta > 0 else 1
        on = step_of_sample(phase, n, st.samples_per_step, j)
        sides = support_side * (-1.0) ** np.arange(j + 1)
        if safe:
            foot_l, foot_w = st.reduced_foot
            box_w = st.reduced_stride_width
        else:
            foot_l, foot_w, box_w = r.foot_length, r.foot_width, r.stride_width
        # Per footstep: full sizes on the fixed support, safe/original ones on free steps.
        half_l = np.array([r.foot_length] + [foot_l] * j) / 2
        half_w = np.array([r.foot_width] + [foot_w] * j) / 2
        widths = np.array([r.stride_width] + [box_w] * j)
        inner = -sides > 0  # the CoM's side is +y above a right foot: y' in [0, W]
        box_lo = np.where(inner, 0.0, -widths)
        box_hi = np.where(inner, widths, 0.0)

        ends = np.arange(self.n_ends)
        jerk_rows, state_rows, steps, slots, x_hi, y_lo, y_hi = [], [], [], [], [], [], []
        self.family_rows: dict[str, slice] = {}
        start = 0

        def add(family: str, jm: np.ndarray, sm: np.ndarray, stp: np.ndarray,
                hx: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> None:
            nonlocal start
            stp_e = np.repeat(stp, self.n_ends)
            e = np.tile(ends, len(stp))
            slot = np.where(stp_e == 0, 0, 1 + (stp_e - 1) * self.n_ends + e)
            jerk_rows.append(np.repeat(jm, self.n_ends, axis=0))
            state_rows.append(np.repeat(sm, self.n_ends, axis=0))
            steps.append(stp_e)
            slots.append(slot)
            x_hi.append(hx[stp_e])
            y_lo.append(lo[stp_e])
            y_hi.append(hi[stp_e])
            self.family_rows[family] = slice(start, start + len(stp_e))
            start += len(stp_e)

        add("cop", pred.cop_jerk, pred.cop_state, on, half_l, -half_w, half_w)
        add("com", pred.pos_jerk, pred.pos_state, on, np.full(j + 1, r.stride_length / 2),
            box_lo, box_hi)
        add("capture", pred.capture_jerk[None, :], pred.capture_state[None, :],
            np.array([j]), half_l, -half_w, half_w)
        self.jerk_rows = np.vstack(jerk_rows)
        self.state_rows = np.vstack(state_rows)
        self.step = np.concatenate(steps)
        self.slot = np.concatenate(slots)
        self.x_hi = np.concatenate(x_hi)
        self.y_lo = np.concatenate(y_lo)
        self.y_hi = np.concatenate(y_hi)
        self.fixed = self.step == 0
        self.free = np.nonzero(~self.fixed)[0]
        self.free_col = self.step[self.free] - 1
        self.n_pairs = len(self.step)
        # The four blocks +x, +y, -x, -y of a pair with angle (c, s) = (cos a, sin a) are
        # +x = cX + sY, +y = -sX + cY, -x = -cX - sY, -y = sX - cY, with X, Y the maps from
        # z to the x and y components of q - s_j (jerks and, on free steps, -1 at s_j).
        lay = Layout(n, j)
        self.jerk_rows4 = np.tile(self.jerk_rows, (4, 1))
        pairs4 = np.tile(np.arange(self.n_pairs), 4)
        self.free4 = np.nonzero(np.tile(~self.fixed, 4))[0]
        col4 = self.step[pairs4[self.free4]] - 1
        self.step_x4 = lay.step(0).start + col4
        self.step_y4 = lay.step(1).start + col4
        self.bound = np.concatenate([self.x_hi, self.y_hi, self.x_hi, -self.y_lo])


def angles(settings: MPCSettings, support: Support, intervals: np.ndarray,
           iterate: Iterate) -> np.ndarray:
    """Angle vector indexed by :attr:`RectTemplate.slot`: the support yaw, then per free step
    its interval ends (safe) or the iterate's yaw (SQP) [rad]."""
    if settings.method == "safe":
        free = intervals if settings.dtheta > 0 else intervals[:, :1]
    else:
        free = iterate.yaws[:, None]
    return np.concatenate([[support.yaw], free.ravel()])


def fill_rect_rows(
    template: RectTemplate,
    layout: Layout,
    G: np.ndarray,
    h: np.ndarray,
    angle: np.ndarray,
    state: np.ndarray,
    support: Support,
    iterate: Iterate | None,
) -> None:
    """Write the ``4 P`` rotated-rectangle rows into ``G[:4P]``, ``h[:4P]``.

    Args:
        template: The phase's pairs.
        layout: Decision vector layout.
        G: Output rows, at least ``4 P`` of them, zero-initialised.
        h: Output bounds.
        angle: Angle vector (see :func:`angles`).
        state: (2, 3) initial state.
        support: Fixed support foot.
        iterate: Linearisation point for the SQP, ``None`` for the safe method.
    """
    t = template
    p = t.n_pairs
    c = np.cos(angle)[t.slot]
    s = np.sin(angle)[t.slot]
    # Point relative to the fixed part of its footstep: state part minus s_0 if fixed.
    ox = t.state_rows @ state[0]
    oy = t.state_rows @ state[1]
    ox[t.fixed] -= support.position[0]
    oy[t.fixed] -= support.position[1]
    # Coefficients of the X and Y maps in each block (see RectTemplate).
    cx = np.concatenate([c, -s, -c, s])
    cy = np.concatenate([s, c, -s, -c])
    rect = G[: 4 * p]
    np.multiply(cx[:, None], t.jerk_rows4, out=rect[:, layout.jerk(0)])
    np.multiply(cy[:, None], t.jerk_rows4, out=rect[:, layout.jerk(1)])
    rect[t.free4, t.step_x4] = -cx[t.free4]
    rect[t.free4, t.step_y4] = -cy[t.free4]
    ax = c * ox + s * oy  # u·(fixed part)
    by = -s * ox + c * oy  # v·(fixed part)
    h[: 4 * p] = t.bound + np.concatenate([-ax, -by, ax, by])
    fr, col = t.free, t.free_col
    if iterate is not None and fr.size:
        # Local coordinates of r* = q* - s*_j at the iterate's yaw.
        rx = t.jerk_rows[fr] @ iterate.jerk[:, 0] + ox[fr] - iterate.steps[col, 0]
        ry = t.jerk_rows[fr] @ iterate.jerk[:, 1] + oy[fr] - iterate.steps[col, 1]
        x_star = c[fr] * rx + s[fr] * ry
        y_star = -s[fr] * rx + c[fr] * ry
        yaw_col = layout.yaw.start + col
        th = iterate.yaws[col]
        for block, coef in enumerate((y_star, -x_star, -y_star, x_star)):
            G[block * p + fr, yaw_col] = coef
            h[block * p + fr] += coef * th


def fill_crossing_rows(
    settings: MPCSettings,
    layout: Layout,
    G: np.ndarray,
    h: np.ndarray,
    angle: np.ndarray,
    n_ends: int,
    support: Support,
    iterate: Iterate | None,
) -> int:
    """Leg-crossing rows (2)/(4): ``side_j v(a)ᵀ (s_{j+1} - s_j) <= -dist`` for each angle ``a``
    of footstep j (the safe distance ``d`` of (5), or ``w`` in the SQP). Returns the count."""
    dist = settings.adapted_distance if iterate is None else settings.robot.separation
    row = 0
    for j in range(settings.free_steps):
        slots = [0] if j == 0 else [1 + (j - 1) * n_ends + e for e in range(n_ends)]
        side = support.side * (-1.0) ** j
        for slot in slots:
            a = angle[slot]
            vx, vy = -np.sin(a) * side, np.cos(a) * side
            G[row, layout.step(0).start + j] = vx
            G[row, layout.step(1).start + j] = vy
            h[row] = -dist
            if j == 0:
                h[row] += vx * support.position[0] + vy * support.position[1]
            else:
                G[row, layout.step(0).start + j - 1] = -vx
                G[row, layout.step(1).start + j - 1] = -vy
                if iterate is not None:
                    rel = iterate.steps[j] - iterate.steps[j - 1]
                    coef = -side * (np.cos(a) * rel[0] + np.sin(a) * rel[1])
                    G[row, layout.yaw.start + j - 1] = coef
                    h[row] += coef * iterate.yaws[j - 1]
            row += 1
    return row


def n_crossing_rows(free_steps: int, n_ends: int) -> int:
    """Number of leg-crossing rows."""
    return 1 + (free_steps - 1) * n_ends


def fill_pedestrian_rows(
    pred: Prediction,
    layout: Layout,
    G: np.ndarray,
    h: np.ndarray,
    state: np.ndarray,
    pedestrians: np.ndarray,
    normals: np.ndarray,
    distance: float,
) -> None:
    """Half-planes ``nᵀ (c_i - m_i) >= D`` from (13), one per pedestrian and sample.

    Args:
        pred: Prediction matrices.
        layout: Decision vector layout.
        G: Output rows (K N of them), zero-initialised.
        h: Output bounds.
        state: (2, 3) initial state.
        pedestrians: (K, N, 2) predicted positions [m].
        normals: (K, N, 2) unit normals pointing from the pedestrians to the CoM side.
        distance: ``D`` [m].
    """
    k, n = pedestrians.shape[:2]
    nx, ny = normals[..., 0], normals[..., 1]  # (K, N)
    g3 = G.reshape(k, n, -1)
    g3[:, :, layout.jerk(0)] = -nx[:, :, None] * pred.pos_jerk[None]
    g3[:, :, layout.jerk(1)] = -ny[:, :, None] * pred.pos_jerk[None]
    cx = pred.pos_state @ state[0]
    cy = pred.pos_state @ state[1]
    h[:] = (
        -distance
        - (nx * pedestrians[..., 0] + ny * pedestrians[..., 1])
        + nx * cx
        + ny * cy
    ).ravel()
