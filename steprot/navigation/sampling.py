"""The sampling navigator: candidate reference velocities scored over a long prediction."""

from __future__ import annotations

import math
from collections import deque

import numpy as np
import numpy.typing as npt
from numba import njit

from steprot.geometry.rotation import wrap_angle
from steprot.navigation.settings import SamplingSettings


class SamplingNavigator:
    """Chooses the MPC's reference velocity among sampled (heading, speed) candidates.

    Every call rolls the robot model (:class:`~steprot.navigation.motion.MotionModel`) out
    under each candidate reference held over the horizon, predicts the seen pedestrians at
    constant velocity, and scores each candidate (:meth:`costs`). When the desired velocity
    keeps ``D + clearance_margin`` from every seen pedestrian over the horizon, it is
    returned unchanged; otherwise the cheapest candidate is, unless the previous choice
    costs at most ``switch_threshold`` more (commitment). See :mod:`steprot.navigation`.

    Args:
        settings: Navigator settings.
    """

    def __init__(self, settings: SamplingSettings | None = None):
        self.settings = settings or SamplingSettings()
        st = self.settings
        self.motion = st.motion
        n_times = max(1, int(round(st.horizon / st.time_step)))
        self.times = st.time_step * np.arange(1, n_times + 1)  # (T,) from now [s]
        # Candidate grid relative to the desired direction: offset 0 comes first.
        self._offsets = wrap_angle(2.0 * np.pi * np.arange(st.headings) / st.headings)  # (H,)
        self._shares = np.asarray(st.speed_shares, dtype=float)  # (S,)
        self._history: deque[tuple[float, np.ndarray]] = deque()
        self._choice: int | None = None  # committed candidate, None while passing through

    def reset(self) -> None:
        """Forget the velocity history and the committed choice."""
        self._history.clear()
        self._choice = None

    @property
    def engaged(self) -> bool:
        """Whether the last reference deviated from the desired velocity."""
        return self._choice is not None

    def candidates(self, desired: npt.ArrayLike) -> np.ndarray:
        """(H * S, 2) candidate references for a desired velocity [m/s].

        Row ``h * S + s`` points ``2π h / H`` away from the desired direction (counter-
        clockwise) at speed share ``s`` of the desired speed.
        """
        want = np.asarray(desired, dtype=float).reshape(2)
        speed = float(np.hypot(want[0], want[1]))
        psi = math.atan2(want[1], want[0]) + self._offsets  # (H,)
        units = np.column_stack([np.cos(psi), np.sin(psi)])  # (H, 2)
        return (units[:, None, :] * (speed * self._shares)[None, :, None]).reshape(-1, 2)

    def reference(
        self,
        time_s: float,
        p_world_com: npt.ArrayLike,
        v_world_com: npt.ArrayLike,
        heading: float,
        pedestrians: npt.ArrayLike,
        pedestrian_velocities: npt.ArrayLike,
        desired: npt.ArrayLike,
    ) -> np.ndarray:
        """Reference velocity for the MPC.

        Args:
            time_s: Time [s]; calls come in increasing time, one per MPC step.
            p_world_com: (2,) CoM position [m].
            v_world_com: (2,) CoM velocity [m/s] (used until a gait cycle has been seen).
            heading: Yaw of the current support foot [rad].
            pedestrians: (K, 2) every pedestrian now [m]; those within
                :attr:`SamplingSettings.sensing_radius` of the CoM are seen.
            pedestrian_velocities: (K, 2) their velocities [m/s].
            desired: (2,) the user's reference velocity now [m/s].

        Returns:
            (2,) world-frame reference velocity [m/s]; ``desired`` itself when its path is
            clear.
        """
        st = self.settings
        heading = float(heading)
        p = np.asarray(p_world_com, dtype=float).reshape(2)
        want = np.asarray(desired, dtype=float).reshape(2)
        v_mean = self._mean_velocity(float(time_s), p, np.asarray(v_world_com, dtype=float))
        peds = np.asarray(pedestrians, dtype=float).reshape(-1, 2)
        vels = np.asarray(pedestrian_velocities, dtype=float).reshape(-1, 2)
        rel = peds - p
        seen = rel[:, 0] ** 2 + rel[:, 1] ** 2 <= st.sensing_radius**2
        if not seen.any() or float(np.hypot(want[0], want[1])) < 1e-9:
            self._choice = None
            return want.copy()
        future = peds[seen][None] + self.times[:, None, None] * vels[seen][None]  # (T, K, 2)
        margin = st.clearance_margin + (st.release_margin if self.engaged else 0.0)
        refs = self.candidates(want)  # (C, 2)
        if self.engaged:  # the desired velocity is rolled out last, with the candidates
            positions, dist = self._predict(p, v_mean, heading, np.vstack([refs, want]), future)
            clear = dist[-1].min() >= st.safety_distance + margin
            positions, dist = positions[:-1], dist[:-1]
        else:  # the desired velocity alone first: when clear, nothing else is needed
            clear = self._predict(p, v_mean, heading, want[None], future)[1].min() >= (
                st.safety_distance + margin
            )
            if not clear:
                positions, dist = self._predict(p, v_mean, heading, refs, future)
        if clear:
            self._choice = None
            return want.copy()
        cost = self.costs(dist, positions[:, -1] - p, want, refs)
        best = int(np.argmin(cost))
        prev = self._choice
        if prev is not None and cost[prev] <= cost[best] + st.switch_threshold:
            best = prev
        self._choice = best
        return refs[best].copy()

    def costs(
        self, dist: np.ndarray, displacement: np.ndarray, desired: np.ndarray, refs: np.ndarray
    ) -> np.ndarray:
        """(C,) cost of each candidate (lower is better).

        ``collision_weight · (1 - t_D / T)`` for the first predicted time ``t_D`` within
        ``D`` (0 if none: earlier is worse), ``intrusion_weight · mean_t ((D + m - d) / m)²₊``
        (``m`` the clearance margin), ``progress_weight · (1 - Δp·ê / (|v_d| T))`` (the
        shortfall along the desired direction ``ê`` after the horizon ``T``), and
        ``switch_weight`` per radian from the previous reference's direction.

        Args:
            dist: (C, T) distance from the predicted CoM to the nearest seen pedestrian [m].
            displacement: (C, 2) predicted CoM displacement over the horizon [m].
            desired: (2,) desired velocity [m/s].
            refs: (C, 2) candidate references [m/s].
        """
        st = self.settings
        horizon = float(self.times[-1])
        hit = dist < st.safety_distance
        first = np.where(hit.any(axis=1), self.times[hit.argmax(axis=1)], horizon)
        collision = 1.0 - first / horizon
        depth = (st.safety_distance + st.clearance_margin - dist) / st.clearance_margin
        intrusion = (np.clip(depth, 0.0, None) ** 2).mean(axis=1)
        speed = float(np.hypot(desired[0], desired[1]))
        shortfall = 1.0 - (displacement @ desired) / (speed * speed * horizon)
        turn = np.zeros(refs.shape[0])
        if self._choice is not None:
            previous = refs[self._choice]
            angle = math.atan2(previous[1], previous[0])
            turn = np.abs(wrap_angle(np.arctan2(refs[:, 1], refs[:, 0]) - angle))
        return (
            st.collision_weight * collision
            + st.intrusion_weight * intrusion
            + st.progress_weight * shortfall
            + st.switch_weight * turn
        )

    def _predict(
        self,
        p: np.ndarray,
        v_mean: np.ndarray,
        heading: float,
        refs: np.ndarray,
        future: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Predicted CoM (C, T, 2) [m] and distance to the nearest pedestrian (C, T) [m].

        Args:
            p: (2,) CoM now [m].
            v_mean: (2,) CoM velocity over the last gait cycle [m/s].
            heading: Feet yaw now [rad].
            refs: (C, 2) references, each held over the horizon [m/s].
            future: (T, K, 2) seen pedestrians at the prediction times [m].
        """
        positions = self.motion.rollout(p, v_mean, heading, refs, self.times).positions
        return positions, _nearest_distance(positions, np.ascontiguousarray(future, dtype=float))

    def _mean_velocity(
        self, time_s: float, p_world_com: np.ndarray, v_world_com: np.ndarray
    ) -> np.ndarray:
        """CoM velocity averaged over the last gait cycle [m/s], from the calls' history.

        The instantaneous velocity sways with the steps; the cycle's mean does not, and it
        is what the MPC aligns the feet with. Until a cycle has been seen, the given
        velocity stands in.
        """
        hist = self._history
        cycle = self.settings.cycle - 1e-9
        if hist and time_s < hist[-1][0]:  # time went back: a new run without reset()
            hist.clear()
        hist.append((time_s, p_world_com.copy()))
        while len(hist) > 1 and time_s - hist[1][0] >= cycle:
            hist.popleft()
        t0, p0 = hist[0]
        if time_s - t0 < cycle:
            return v_world_com.reshape(2)
        return (p_world_com - p0) / (time_s - t0)


@njit(cache=True)
def _nearest_distance(
    positions: np.ndarray, future: np.ndarray
) -> np.ndarray:  # pragma: no cover - compiled
    """(C, T) distance from each predicted CoM (C, T, 2) to the nearest of (T, K, 2) [m].

    Compiled (as the rollout, :mod:`steprot.navigation.motion`): as one NumPy broadcast it
    built a (C, T, K, 2) array at every MPC step.
    """
    n, n_times = positions.shape[0], positions.shape[1]
    out = np.full((n, n_times), np.inf)
    for c in range(n):
        for t in range(n_times):
            best = np.inf
            for k in range(future.shape[1]):
                dx = positions[c, t, 0] - future[t, k, 0]
                dy = positions[c, t, 1] - future[t, k, 1]
                best = min(best, dx * dx + dy * dy)
            out[c, t] = math.sqrt(best)
    return out
