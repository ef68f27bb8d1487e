"""Inequality rows of the walking QP: safe linear constraints, or the SQP's linearisations.

Every footstep constraint of the paper bounds a point ``q`` relative to a footstep ``s_j``
along a direction ``d(a + o) = (cos(a + o), sin(a + o))`` set by an angle ``a`` (a yaw) and
a fixed offset ``o``, as a two-sided row::

    b_lo <= d(a + o)ᵀ (q - s_j) <= b_hi

- CoP (6)/(8) and capture point (15)/(16), ``q`` the CoP or ``ξ_N``: offsets 0 and π/2 give
  the foot's length and width bounds;
- CoM box (10)/(11), ``q`` the CoM: the same with the box's bounds;
- leg crossing (2)/(4), ``q = s_{j+1}``: the offset ±π/2 that points away from the side foot
  j+1 goes, with ``b_hi = -d`` (and ``b_lo = -step_width`` when the robot limits it);
- the optional step box, ``q = s_{j+1}`` along foot j: ``[-step_backward, step_forward]``.
  These are upper bounds of a cosine in the yaw: safe at both interval ends once shrunk by
  ``cos(Δθ/2)``, as (7) and (12) do (the nearer end is within Δθ/2 of the maximum).

Which points, steps, offsets and bounds occur depends only on the step phase and the support
side, so it is laid out once in a :class:`RowTemplate`; a build fills in the angles and the
state. The safe method imposes the rows of every free step at both ends of its rotation
interval, with the reduced sizes and the distance ``d`` of (5), and no yaw column. The SQP
imposes the original sizes at the iterate's yaw ``θ*`` and linearises in the yaw:
``d(θ + o)ᵀ r ≈ d(θ* + o)ᵀ r + (d(θ* + o + π/2)ᵀ r*) (θ - θ*)``, ``r* = q* - s*_j``.
The fixed support foot's yaw is known, so its rows are exact in both methods.
"""

from __future__ import annotations

import math

import numpy as np

from steprot.mpc import kernels
from steprot.mpc.layout import Iterate, Layout, Support
from steprot.mpc.model import Prediction
from steprot.mpc.schedule import step_of_sample
from steprot.mpc.settings import MPCSettings

_AXES = np.array([0.0, np.pi / 2])  # a rectangle's length and width directions


class RowTemplate:
    """The footstep rows of one (phase, support side), laid out once.

    Row ``r`` reads ``lower_r <= d(angle[slot_r] + offset_r)ᵀ (q_r - s_r) <= upper_r`` with
    ``q_r - s_r = axis_map_r · [jerks, steps] (per axis) + state_rows_r · x0 - fixed_r s_0``.

    Attributes:
        axis_map: (R, N + J) map from one axis' variables to that axis' component of q - s.
        state_rows: (R, 3) map from the axis' initial state.
        fixed: (R,) 1.0 where the reference footstep is the fixed support (s_0 subtracted).
        slot: (R,) index of the row's angle in the build's angle vector.
        offset: (R,) direction offset [rad].
        lower, upper: (R,) bounds for the method (safe or SQP sizes); -inf where one-sided.
        yaw_step: (R,) free footstep (1..J) whose yaw is the row's angle, 0 for the support.
        family_rows: Row indices of each family ("cop", "com", "capture", "crossing").
        n_ends: Angles per free footstep (2 for the safe method with Δθ > 0, else 1).
    """

    def __init__(self, settings: MPCSettings, pred: Prediction, phase: int, support_side: int):
        st, r = settings, settings.robot
        n, j = st.horizon, st.free_steps
        safe = st.method == "safe"
        self.n_ends = 2 if safe and st.dtheta > 0 else 1
        on = step_of_sample(phase, n, st.samples_per_step, j)
        sides = support_side * (-1.0) ** np.arange(j + 1)
        if safe:
            foot_l, foot_w = st.reduced_foot
            box_w = st.reduced_stride_width
            dist = st.adapted_distance
        else:
            foot_l, foot_w, box_w = r.foot_length, r.foot_width, r.stride_width
            dist = r.separation
        # Per footstep: full sizes on the fixed support, safe/original ones on free steps.
        half_l = np.array([r.foot_length] + [foot_l] * j) / 2
        half_w = np.array([r.foot_width] + [foot_w] * j) / 2
        widths = np.array([r.stride_width] + [box_w] * j)
        inner = -sides > 0  # the CoM box is y' in [0, W] above a right foot, [-W, 0] a left
        box_lo = np.where(inner, 0.0, -widths)
        box_hi = np.where(inner, widths, 0.0)
        half_len = np.full(j + 1, r.stride_length / 2)

        # (family, axis map, state rows, footstep, angle slot, offset, lower, upper)
        blocks: list[
            tuple[
                str,
                np.ndarray,
                np.ndarray,
                np.ndarray,
                np.ndarray,
                np.ndarray,
                np.ndarray,
                np.ndarray,
            ]
        ] = []

        def slots_of(step: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            """Repeat each entry per angle of its footstep; return (steps, slots)."""
            reps = np.where(step == 0, 1, self.n_ends)
            stp = np.repeat(step, reps)
            e = np.concatenate([np.arange(k) for k in reps])
            return stp, np.where(stp == 0, 0, 1 + (stp - 1) * self.n_ends + e)

        def rect(
            name: str,
            jerk: np.ndarray,
            state: np.ndarray,
            step: np.ndarray,
            hx: np.ndarray,
            lo: np.ndarray,
            hi: np.ndarray,
        ) -> None:
            # Point rows (jerk, state maps) on footstep `step`: length and width per angle.
            idx = np.repeat(np.arange(len(step)), np.where(step == 0, 1, self.n_ends))
            stp, slot = slots_of(step)
            k = len(stp)
            amap = np.zeros((k, n + j))
            amap[:, :n] = jerk[idx]
            free = stp > 0
            amap[free, n + stp[free] - 1] = -1.0
            blocks.append(
                (
                    name,
                    np.tile(amap, (2, 1)),
                    np.tile(state[idx], (2, 1)),
                    np.tile(stp, 2),
                    np.tile(slot, 2),
                    np.repeat(_AXES, k),
                    np.concatenate([-hx[stp], lo[stp]]),
                    np.concatenate([hx[stp], hi[stp]]),
                )
            )

        rect("cop", pred.cop_jerk, pred.cop_state, on, half_l, -half_w, half_w)
        rect("com", pred.pos_jerk, pred.pos_state, on, half_len, box_lo, box_hi)
        # The robot may ask the capture point to stop a margin inside the last foot.
        cap_l = half_l - r.capture_margin
        cap_w = half_w - r.capture_margin
        rect(
            "capture",
            pred.capture_jerk[None, :],
            pred.capture_state[None, :],
            np.array([j]),
            cap_l,
            -cap_w,
            cap_w,
        )
        # Leg crossing: q = s_{k+1}, reference s_k, for every angle of footstep k < J.
        stp, slot = slots_of(np.arange(j))
        amap = np.zeros((len(stp), n + j))
        amap[np.arange(len(stp)), n + stp] = 1.0  # + s_{k+1}
        free = stp > 0
        amap[np.nonzero(free)[0], n + stp[free] - 1] = -1.0  # - s_k
        # Upper bounds of a cosine in the yaw of a free step shrink by cos(Δθ/2) (safe).
        shrink = np.where(stp > 0, math.cos(st.dtheta / 2) if safe else 1.0, 1.0)
        far = np.inf if r.step_width is None else r.step_width
        blocks.append(
            (
                "crossing",
                amap,
                np.zeros((len(stp), 3)),
                stp,
                slot,
                # The row's direction points away from the next foot's side: d(.)ᵀΔs <= -d.
                np.where(sides[stp] > 0, np.pi / 2, -np.pi / 2),
                -far * shrink,
                np.full(len(stp), -dist),
            )
        )
        if r.step_forward is not None or r.step_backward is not None:
            fwd = np.inf if r.step_forward is None else r.step_forward
            back = np.inf if r.step_backward is None else r.step_backward
            blocks.append(
                (
                    "step",
                    amap,
                    np.zeros((len(stp), 3)),
                    stp,
                    slot,
                    np.zeros(len(stp)),
                    -back * shrink,
                    fwd * shrink,
                )
            )

        self.family_rows: dict[str, np.ndarray] = {}
        start = 0
        for name, amap, *_ in blocks:
            self.family_rows[name] = np.arange(start, start + len(amap))
            start += len(amap)
        self.axis_map = np.vstack([b[1] for b in blocks])
        self.state_rows = np.vstack([b[2] for b in blocks])
        step_all = np.concatenate([b[3] for b in blocks])
        self.slot = np.concatenate([b[4] for b in blocks])
        self.offset = np.concatenate([b[5] for b in blocks])
        self.lower = np.concatenate([b[6] for b in blocks])
        self.upper = np.concatenate([b[7] for b in blocks])
        # Crossing rows take s_k as reference: fixed when k = 0. Point rows: when on s_0.
        self.fixed = (step_all == 0).astype(float)
        self.yaw_step = step_all
        # State and support enter through one product: [state_rows, -fixed] @ [x0ᵀ; s_0].
        self.affine = np.column_stack([self.state_rows, -self.fixed])  # (R, 4)
        self.free_rows = np.nonzero(step_all > 0)[0]
        self.n_rows = len(self.upper)
        # One-sided rows a solver without two-sided rows needs (finite sides).
        self.n_one_sided = int(np.isfinite(self.lower).sum() + np.isfinite(self.upper).sum())


def angles(
    settings: MPCSettings, support: Support, intervals: np.ndarray, iterate: Iterate
) -> np.ndarray:
    """Angle vector indexed by :attr:`RowTemplate.slot` [rad].

    The support foot's yaw, then per free step its interval ends (safe) or the iterate's yaw
    (SQP).
    """
    if settings.method == "safe":
        free = intervals if settings.dtheta > 0 else intervals[:, :1]
    else:
        free = iterate.yaws[:, None]
    return np.concatenate([[support.yaw], free.ravel()])


def fill_footstep_rows(
    template: RowTemplate,
    layout: Layout,
    A: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    angle: np.ndarray,
    state: np.ndarray,
    support: Support,
    iterate: Iterate | None,
) -> None:
    """Write the template's rows into ``A[:R]``, ``lower[:R]``, ``upper[:R]``.

    Args:
        template: The phase's rows.
        layout: Decision vector layout.
        A: Output rows, at least ``R`` of them, zero-initialised.
        lower: Output lower bounds.
        upper: Output upper bounds.
        angle: Angle vector (see :func:`angles`).
        state: (2, 3) initial state.
        support: Fixed support foot.
        iterate: Linearisation point for the SQP, ``None`` for the safe method.
    """
    t = template
    kernels.fill_footstep_rows(
        t.axis_map,
        t.affine,
        t.slot,
        t.offset,
        t.lower,
        t.upper,
        angle,
        state,
        support.position,
        A,
        lower,
        upper,
    )
    if iterate is None or not t.free_rows.size:
        return
    # SQP: the yaw column. With r* = q* - s*_j at the iterate, the yaw derivative of
    # d(θ + o)ᵀ r* is d(θ + o + π/2)ᵀ r* = -sin(.) r*_x + cos(.) r*_y.
    fr = t.free_rows
    a = angle[t.slot[fr]] + t.offset[fr]
    cx, cy = np.cos(a), np.sin(a)
    z_axes = np.column_stack(
        [
            np.concatenate([iterate.jerk[:, 0], iterate.steps[:, 0]]),
            np.concatenate([iterate.jerk[:, 1], iterate.steps[:, 1]]),
        ]
    )  # (N + J, 2)
    r_star = t.axis_map[fr] @ z_axes + t.affine[fr] @ np.vstack([state.T, support.position])
    coef = -cy * r_star[:, 0] + cx * r_star[:, 1]
    k = t.yaw_step[fr] - 1
    A[fr, layout.yaw.start + k] = coef
    # The row now reads ... + coef θ: its constant coef θ* moves into the bounds.
    constant = coef * iterate.yaws[k]
    lower[fr] += constant
    upper[fr] += constant


def fill_pedestrian_rows(
    pred: Prediction,
    layout: Layout,
    A: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    first_row: int,
    state: np.ndarray,
    pedestrians: np.ndarray,
    guess: np.ndarray,
    distance: float,
) -> None:
    """Half-planes ``nᵀ (c_i - m_i) >= D`` of (13), one per pedestrian and sample.

    Each normal ``n`` points from a predicted pedestrian to the CoM trajectory ``guess`` the
    constraints are linearised around (the previous plan shifted), so the half-plane is
    tangent to the disc of radius ``D`` on the side the robot is. Rows ``first_row + k N + i``
    of ``A`` (zero-initialised) get the jerk columns; their lower bounds are ``-inf``.

    Args:
        pred: Prediction matrices.
        layout: Decision vector layout.
        A: Output rows.
        lower: Output lower bounds.
        upper: Output upper bounds.
        first_row: Row of the first pedestrian's first sample.
        state: (2, 3) initial state.
        pedestrians: (K, N, 2) predicted positions [m].
        guess: (N, 2) CoM trajectory to linearise around [m].
        distance: ``D`` [m].
    """
    kernels.fill_pedestrian_rows(
        pred.pos_jerk,
        pred.pos_state @ state.T,  # (N, 2): CoM with zero jerk
        pedestrians,
        guess,
        distance,
        first_row,
        0,  # x jerks: columns [0, N)
        layout.axis_size,  # y jerks
        A,
        lower,
        upper,
    )
