"""Inequality rows of the walking QP: safe linear constraints, or the SQP's linearisations.

Every footstep constraint of the paper bounds a point ``q`` relative to a footstep ``s_j``
along a direction ``d(a + o) = (cos(a + o), sin(a + o))`` set by an angle ``a`` (a yaw) and
a fixed offset ``o``, as a two-sided row::

    b_lo <= d(a + o)ᵀ (q - s_j) <= b_hi

- CoP (6)/(8) and capture point (15)/(16), ``q`` the CoP or ``ξ_N``: offsets 0 and π/2 give
  the foot's length and width bounds (the CoP's moved inwards per sample by
  ``MPCSettings.cop_insets``, the tightening);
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
from typing import NamedTuple

import numpy as np

from steprot.geometry.constraints import Side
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
        st = settings
        self.n_ends = 2 if st.method == "safe" and st.dtheta > 0 else 1
        layout = _Slots(st.horizon, st.free_steps, self.n_ends)
        on = step_of_sample(phase, st.horizon, st.samples_per_step, st.free_steps)
        sizes = _Sizes.of(st, support_side)
        blocks = [
            layout.points("cop", pred.cop_jerk, pred.cop_state, on, sizes.foot, st.cop_insets),
            layout.points("com", pred.pos_jerk, pred.pos_state, on, sizes.com_box),
            # The robot may ask the capture point to stop a margin inside the last foot.
            layout.points(
                "capture",
                pred.capture_jerk[None, :],
                pred.capture_state[None, :],
                np.array([st.free_steps]),
                sizes.capture,
            ),
            *layout.next_foot(sizes),
        ]
        self.family_rows: dict[str, np.ndarray] = {}
        start = 0
        for block in blocks:
            self.family_rows[block.family] = np.arange(start, start + len(block.upper))
            start += len(block.upper)
        self.axis_map = np.vstack([b.axis_map for b in blocks])
        self.state_rows = np.vstack([b.state_rows for b in blocks])
        step_all = np.concatenate([b.step for b in blocks])
        self.slot = np.concatenate([b.slot for b in blocks])
        self.offset = np.concatenate([b.offset for b in blocks])
        self.lower = np.concatenate([b.lower for b in blocks])
        self.upper = np.concatenate([b.upper for b in blocks])
        # Crossing rows take s_k as reference: fixed when k = 0. Point rows: when on s_0.
        self.fixed = (step_all == 0).astype(float)
        self.yaw_step = step_all
        # State and support enter through one product: [state_rows, -fixed] @ [x0ᵀ; s_0].
        self.affine = np.column_stack([self.state_rows, -self.fixed])  # (R, 4)
        self.free_rows = np.nonzero(step_all > 0)[0]
        self.n_rows = len(self.upper)
        # One-sided rows a solver without two-sided rows needs (finite sides).
        self.n_one_sided = int(np.isfinite(self.lower).sum() + np.isfinite(self.upper).sum())


class _Block(NamedTuple):
    """Rows of one family (see :class:`RowTemplate` for the meaning of each array)."""

    family: str
    axis_map: np.ndarray  # (R, N + J)
    state_rows: np.ndarray  # (R, 3)
    step: np.ndarray  # (R,) reference footstep
    slot: np.ndarray  # (R,) angle slot
    offset: np.ndarray  # (R,) [rad]
    lower: np.ndarray  # (R,)
    upper: np.ndarray  # (R,)


class _Rect(NamedTuple):
    """Half-length along a footstep and lateral bounds, per footstep (support first)."""

    half_length: np.ndarray  # (J + 1,)
    lateral_lo: np.ndarray  # (J + 1,)
    lateral_hi: np.ndarray  # (J + 1,)


class _Sizes(NamedTuple):
    """The rectangles and distances of one method and support side."""

    foot: _Rect  # CoP in the foot (6)/(8)
    com_box: _Rect  # CoM box (10)/(11)
    capture: _Rect  # terminal capture point (15)/(16)
    distance: float  # leg-crossing distance: d of (5) (safe), the separation (SQP)
    shrink: float  # cos(Δθ/2) on a free step's cosine upper bounds (safe), else 1
    step_width: float  # largest lateral distance between consecutive feet [m], inf if none
    step_forward: float  # largest forward offset along the previous foot [m]
    step_backward: float  # largest backward offset [m]
    region_angles: np.ndarray  # (E,) outer edge normals' angles, right previous foot [rad]
    region_offsets: np.ndarray  # (E,) their offsets b_e >= 0 [m]
    sides: np.ndarray  # (J + 1,) +1 left, -1 right

    @classmethod
    def of(cls, st: MPCSettings, support_side: int) -> _Sizes:
        r, j = st.robot, st.free_steps
        safe = st.method == "safe"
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
        sides = support_side * (-1.0) ** np.arange(j + 1)
        inner = -sides > 0  # the CoM box is y' in [0, W] above a right foot, [-W, 0] a left
        box = _Rect(
            np.full(j + 1, r.stride_length / 2),
            np.where(inner, 0.0, -widths),
            np.where(inner, widths, 0.0),
        )
        cap_l, cap_w = half_l - r.capture_margin, half_w - r.capture_margin
        angles, offsets = np.zeros(0), np.zeros(0)
        if r.step_region is not None:
            normals, offsets = r.step_region.for_stance(Side.RIGHT).halfplanes()
            angles = np.arctan2(normals[:, 1], normals[:, 0])
        return cls(
            foot=_Rect(half_l, -half_w, half_w),
            com_box=box,
            capture=_Rect(cap_l, -cap_w, cap_w),
            distance=dist,
            shrink=math.cos(st.dtheta / 2) if safe else 1.0,
            step_width=np.inf if r.step_width is None else r.step_width,
            step_forward=np.inf if r.step_forward is None else r.step_forward,
            step_backward=np.inf if r.step_backward is None else r.step_backward,
            region_angles=angles,
            region_offsets=offsets,
            sides=sides,
        )


class _Slots:
    """Which angles a row of a footstep uses: the support's yaw, or a free step's ends."""

    def __init__(self, horizon: int, free_steps: int, n_ends: int):
        self.n, self.j, self.n_ends = horizon, free_steps, n_ends

    def expand(self, step: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Repeat each entry per angle of its footstep: (source index, steps, slots)."""
        reps = np.where(step == 0, 1, self.n_ends)
        index = np.repeat(np.arange(len(step)), reps)
        stp = np.repeat(step, reps)
        e = np.concatenate([np.arange(k) for k in reps])
        return index, stp, np.where(stp == 0, 0, 1 + (stp - 1) * self.n_ends + e)

    def points(
        self,
        family: str,
        jerk: np.ndarray,
        state: np.ndarray,
        step: np.ndarray,
        rect: _Rect,
        inset: np.ndarray | None = None,
    ) -> _Block:
        """A point (CoP, CoM, capture point) in a rectangle on footstep ``step``.

        Its length and width rows, per angle of the footstep; ``inset`` (per point) moves
        both sides of each inwards [m] (the CoP tightening).
        """
        n, j = self.n, self.j
        idx, stp, slot = self.expand(step)
        k = len(stp)
        amap = np.zeros((k, n + j))
        amap[:, :n] = jerk[idx]
        free = stp > 0
        amap[free, n + stp[free] - 1] = -1.0
        cut = 0.0 if inset is None else np.tile(inset[idx], 2)
        return _Block(
            family,
            np.tile(amap, (2, 1)),
            np.tile(state[idx], (2, 1)),
            np.tile(stp, 2),
            np.tile(slot, 2),
            np.repeat(_AXES, k),
            np.concatenate([-rect.half_length[stp], rect.lateral_lo[stp]]) + cut,
            np.concatenate([rect.half_length[stp], rect.lateral_hi[stp]]) - cut,
        )

    def next_foot(self, sizes: _Sizes) -> list[_Block]:
        """Where foot k + 1 may go from foot k, for every angle of footstep k < J.

        The leg crossing (2)/(4) and, when the robot has one, its step box.
        """
        n, j = self.n, self.j
        _, stp, slot = self.expand(np.arange(j))
        amap = np.zeros((len(stp), n + j))
        amap[np.arange(len(stp)), n + stp] = 1.0  # + s_{k+1}
        free = stp > 0
        amap[np.nonzero(free)[0], n + stp[free] - 1] = -1.0  # - s_k
        # Upper bounds of a cosine in the yaw of a free step shrink by cos(Δθ/2) (safe).
        shrink = np.where(stp > 0, sizes.shrink, 1.0)
        zeros = np.zeros((len(stp), 3))
        blocks = [
            _Block(
                "crossing",
                amap,
                zeros,
                stp,
                slot,
                # The row's direction points away from the next foot's side: d(.)ᵀΔs <= -d.
                np.where(sizes.sides[stp] > 0, np.pi / 2, -np.pi / 2),
                -sizes.step_width * shrink,
                np.full(len(stp), -sizes.distance),
            )
        ]
        if math.isfinite(sizes.step_forward) or math.isfinite(sizes.step_backward):
            blocks.append(
                _Block(
                    "step",
                    amap,
                    zeros,
                    stp,
                    slot,
                    np.zeros(len(stp)),
                    -sizes.step_backward * shrink,
                    sizes.step_forward * shrink,
                )
            )
        if len(sizes.region_angles):
            blocks.append(self._region_block(sizes, amap, stp, slot, shrink))
        return blocks

    @staticmethod
    def _region_block(
        sizes: _Sizes, amap: np.ndarray, stp: np.ndarray, slot: np.ndarray, shrink: np.ndarray
    ) -> _Block:
        """The step region's outer edges ``n_eᵀ R(θ_k)ᵀ (s_{k+1} − s_k) <= b_e``.

        Each at every angle of footstep k: the direction ``R(θ_k) n_e`` is the angle
        ``θ_k + φ_e`` after a right foot, ``θ_k − φ_e`` after a left one (the mirrored
        region).
        """
        e = len(sizes.region_angles)
        k = len(stp)
        mirror = np.where(sizes.sides[stp] > 0, -1.0, 1.0)  # (k,) left previous foot: mirror
        return _Block(
            "step",
            np.tile(amap, (e, 1)),
            np.zeros((e * k, 3)),
            np.tile(stp, e),
            np.tile(slot, e),
            (sizes.region_angles[:, None] * mirror[None, :]).ravel(),
            np.full(e * k, -np.inf),
            (sizes.region_offsets[:, None] * shrink[None, :]).ravel(),
        )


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
