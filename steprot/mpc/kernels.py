"""Compiled loops of the QP build: the rows that change at every MPC iteration.

A build writes a few hundred short rows; as NumPy expressions that is some forty array calls
of a few microseconds each, most of the build's time (``scripts/bench_breakdown.py``). These
loops write the same numbers in one pass each, compiled by Numba (cached on disk after the
first call of a process, ``cache=True``). What the rows mean is documented where they are laid
out, in :mod:`steprot.mpc.rows`; the functions here only evaluate them.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# A pedestrian exactly on the linearisation point: the half-plane is taken behind it,
# towards -x, where the crowd comes from ahead of the robot.
_DEGENERATE = 1e-9  # [m]


@njit(cache=True)
def fill_footstep_rows(
    axis_map: np.ndarray,
    affine: np.ndarray,
    slot: np.ndarray,
    offset: np.ndarray,
    bound_lower: np.ndarray,
    bound_upper: np.ndarray,
    angle: np.ndarray,
    state: np.ndarray,
    support: np.ndarray,
    A: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Rows ``lower_r <= d(angle[slot_r] + offset_r)ᵀ (q_r - s_r) <= upper_r``.

    With ``q_r - s_r = axis_map_r · z_axis + affine_r · [x0_axis, s_0,axis]`` per axis, the
    row's x and y parts are ``cos · axis_map_r`` and ``sin · axis_map_r``, and the constant
    part moves into the bounds.

    Args:
        axis_map: (R, M) map from one axis' variables (jerks, steps) to that axis of q - s.
        affine: (R, 4) map from ``[x0_axis (3), s_0,axis]`` to that axis of q - s.
        slot: (R,) index of each row's angle in ``angle``.
        offset: (R,) direction offset [rad].
        bound_lower: (R,) lower bounds of ``d(.)ᵀ (q - s)``, ``-inf`` where one-sided.
        bound_upper: (R,) upper bounds.
        angle: (1 + 2 J) angles: the support's yaw, then each free step's interval ends
            (safe method; (1 + J) with Δθ = 0), or each free step's yaw (SQP) [rad].
        state: (2, 3) initial CoM state.
        support: (2,) fixed support foot [m].
        A: Output, (≥ R, ≥ 2 M); columns ``[0, M)`` get the x part, ``[M, 2 M)`` the y part.
        lower: Output lower bounds, (≥ R,).
        upper: Output upper bounds, (≥ R,).
    """
    n_rows, m = axis_map.shape
    c = np.empty(n_rows)
    s = np.empty(n_rows)
    for r in range(n_rows):
        a = angle[slot[r]] + offset[r]
        c[r] = math.cos(a)
        s[r] = math.sin(a)
        fx = affine[r, 3] * support[0]
        fy = affine[r, 3] * support[1]
        for i in range(3):
            fx += affine[r, i] * state[0, i]
            fy += affine[r, i] * state[1, i]
        shift = c[r] * fx + s[r] * fy
        lower[r] = bound_lower[r] - shift
        upper[r] = bound_upper[r] - shift
    # Column by column: A is column-major (as qpmad reads it).
    for col in range(m):
        for r in range(n_rows):
            v = axis_map[r, col]
            A[r, col] = c[r] * v
            A[r, m + col] = s[r] * v


@njit(cache=True)
def fill_pedestrian_rows(
    pos_jerk: np.ndarray,
    com_free: np.ndarray,
    predicted: np.ndarray,
    guess: np.ndarray,
    distance: float,
    first_row: int,
    jerk_x: int,
    jerk_y: int,
    A: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Half-planes ``nᵀ (c_i - m_ki) >= D`` of eq. (13), linearised at a CoM guess.

    ``n`` is the unit vector from the predicted pedestrian ``m_ki`` to the guess ``ĉ_i``, so
    the half-plane is tangent to the disc of radius D on the robot's side. With
    ``c_i = com_free_i + pos_jerk_i · jerks`` the row is ``-nᵀ pos_jerk_i · jerks <=
    nᵀ (com_free_i - m_ki) - D``; row ``first_row + k N + i``.

    Args:
        pos_jerk: (N, N) CoM position per unit jerk (one axis).
        com_free: (N, 2) CoM with zero jerk [m].
        predicted: (K, N, 2) predicted pedestrian positions [m].
        guess: (N, 2) CoM trajectory the half-planes are linearised around [m].
        distance: Safety distance D [m].
        first_row: Row of pedestrian 0, sample 0.
        jerk_x: First column of the x jerks.
        jerk_y: First column of the y jerks.
        A: Output rows, zero-initialised: only the entries ``col <= i`` of each sample's jerk
            columns are written (``pos_jerk`` is lower triangular: jerk ``col`` moves the CoM
            from sample ``col`` on); the other columns are left as they are.
        lower: Output lower bounds (set to ``-inf``).
        upper: Output upper bounds.
    """
    n_peds, n = predicted.shape[0], predicted.shape[1]
    nx = np.empty(n_peds * n)
    ny = np.empty(n_peds * n)
    for k in range(n_peds):
        for i in range(n):
            dx = guess[i, 0] - predicted[k, i, 0]
            dy = guess[i, 1] - predicted[k, i, 1]
            norm = math.sqrt(dx * dx + dy * dy)
            q = k * n + i
            if norm > _DEGENERATE:
                nx[q], ny[q] = dx / norm, dy / norm
            else:
                nx[q], ny[q] = -1.0, 0.0
            row = first_row + q
            lower[row] = -np.inf
            upper[row] = (
                nx[q] * (com_free[i, 0] - predicted[k, i, 0])
                + ny[q] * (com_free[i, 1] - predicted[k, i, 1])
                - distance
            )
    # Column by column (A is column-major); jerk `col` moves the CoM from sample `col` on.
    for col in range(n):
        for k in range(n_peds):
            for i in range(col, n):
                v = pos_jerk[i, col]
                q = k * n + i
                A[first_row + q, jerk_x + col] = -nx[q] * v
                A[first_row + q, jerk_y + col] = -ny[q] * v


@njit(cache=True)
def predict_in_view(
    centre: np.ndarray,
    positions: np.ndarray,
    velocities: np.ndarray,
    times: np.ndarray,
    radius: float,
) -> np.ndarray:  # pragma: no cover - compiled
    """Constant-velocity predictions of the pedestrians within ``radius`` of ``centre``.

    Args:
        centre: (2,) centre of the field of view [m].
        positions: (K, 2) pedestrian positions now [m].
        velocities: (K, 2) their velocities [m/s].
        times: (N,) prediction times [s].
        radius: Field-of-view radius [m].

    Returns:
        (K_in, N, 2) predicted positions of those in view, in their order [m].
    """
    r2 = radius * radius
    inside = np.empty(positions.shape[0], dtype=np.int64)
    count = 0
    for k in range(positions.shape[0]):
        dx = positions[k, 0] - centre[0]
        dy = positions[k, 1] - centre[1]
        if dx * dx + dy * dy <= r2:
            inside[count] = k
            count += 1
    out = np.empty((count, times.shape[0], 2))
    for j in range(count):
        k = inside[j]
        for i in range(times.shape[0]):
            out[j, i, 0] = positions[k, 0] + times[i] * velocities[k, 0]
            out[j, i, 1] = positions[k, 1] + times[i] * velocities[k, 1]
    return out


@njit(cache=True)
def fill_objective(
    grad_state: np.ndarray,
    grad_support: np.ndarray,
    grad_reference: np.ndarray,
    state: np.ndarray,
    support: np.ndarray,
    reference: np.ndarray,
    yaws: np.ndarray,
    heading: np.ndarray,
    alignment: float,
    regularisation: float,
    g: np.ndarray,
    H: np.ndarray,
    factor: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Gradient and yaw block of the objective (17) at an iterate.

    Per axis the gradient is ``grad_state · x0_axis + grad_support s_0,axis +
    grad_reference ċ_ref,axis``. The alignment residual ``r(θ) = cos θ v̄_y - sin θ v̄_x`` of
    each free step, linearised at the iterate's yaw ``θ*`` as ``r* + a (θ - θ*)`` with
    ``a = -(cos θ* v̄_x + sin θ* v̄_y)``, and the regularisation ``(θ - θ*)²`` give the yaw
    block: ``H_jj = reg + w a²``, ``g_j = -reg θ* + w a (r* - a θ*)``.

    Args:
        grad_state: (M, 3) gradient of one axis per unit initial state of that axis.
        grad_support: (M,) gradient per unit support-foot coordinate.
        grad_reference: (M,) gradient per unit reference velocity.
        state: (2, 3) initial CoM state.
        support: (2,) fixed support foot [m].
        reference: (2,) reference velocity [m/s].
        yaws: (J,) the iterate's yaws [rad].
        heading: (2,) velocity the feet align with [m/s].
        alignment: Weight ``w`` of the alignment residual.
        regularisation: Weight ``reg`` of the yaw regularisation.
        g: Output gradient, (2 M + J,).
        H: Hessian, its yaw diagonal written, (2 M + J, 2 M + J).
        factor: Inverse Cholesky factor, its yaw diagonal written.
    """
    m = grad_state.shape[0]
    for axis in range(2):
        for r in range(m):
            g[axis * m + r] = (
                grad_state[r, 0] * state[axis, 0]
                + grad_state[r, 1] * state[axis, 1]
                + grad_state[r, 2] * state[axis, 2]
                + grad_support[r] * support[axis]
                + grad_reference[r] * reference[axis]
            )
    vx, vy = heading[0], heading[1]
    for j in range(yaws.shape[0]):
        th = yaws[j]
        c, s = math.cos(th), math.sin(th)
        r0 = c * vy - s * vx
        a = -(c * vx + s * vy)
        col = 2 * m + j
        h = regularisation + alignment * a * a
        H[col, col] = h
        factor[col, col] = 1.0 / math.sqrt(h)
        g[col] = -regularisation * th + alignment * a * (r0 - a * th)


def warm_up() -> None:
    """Load (or compile) every loop for the argument types the QP build passes.

    Numba compiles at a function's first call, or loads the cached machine code then (≈ 0.1 s
    a function): a QP builder calls this when it is made, so that the first MPC step of a
    walk or a campaign run is not the slow one. Later calls cost a few microseconds.
    """
    rows, cols = 2, 3
    C, F = np.zeros((rows, cols)), np.zeros((rows, 2 * cols + 1), order="F")
    vec, pair, state = np.zeros(rows), np.zeros(2), np.zeros((2, 3))
    slot = np.zeros(rows, dtype=np.int64)
    fill_footstep_rows(
        C,
        np.zeros((rows, 4)),
        slot,
        vec,
        vec,
        vec,
        vec,
        state,
        pair,
        F,
        np.empty(rows),
        np.empty(rows),
    )
    n = 2
    pos_jerk, traj = np.zeros((n, n)), np.zeros((n, 2))
    peds = np.ones((1, n, 2))
    fill_pedestrian_rows(
        pos_jerk,
        traj,
        peds,
        traj,
        1.0,
        0,
        0,
        n,
        np.zeros((n, 2 * n), order="F"),
        np.empty(n),
        np.empty(n),
    )
    m = 2
    size = 2 * m + 1
    fill_objective(
        np.zeros((m, 3)),
        np.zeros(m),
        np.zeros(m),
        state,
        pair,
        pair,
        np.zeros(1),
        pair,
        1.0,
        1.0,
        np.empty(size),
        np.zeros((size, size)),
        np.zeros((size, size), order="F"),
    )
    predict_in_view(pair, np.zeros((1, 2)), np.zeros((1, 2)), np.zeros(n), 1.0)
