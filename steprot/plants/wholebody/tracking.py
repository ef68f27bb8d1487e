"""Tracking the MPC's CoM: what the MPC is told, the IK's CoM target, the DCM feedback.

- :meth:`Tracking.mpc_state`: the sensed CoM state (position and velocity of the robot's
  CoM as the controller gets them, :mod:`steprot.plants.wholebody.estimator`; acceleration
  from the LIPM ``c̈ = (g/h)(c − p)`` with the executed plan's CoP),
  without the swing feed-forward, moved from the executed plan's state by ``state_feedback``
  and by all of a capture-point error's excess beyond ``state_feedback_limit``
  (:func:`~steprot.plants.wholebody.feedback.partial_state`);
- :meth:`Tracking.com_target`: at the IK rate, the plan's CoM as increments to the IK's own
  CoM, plus the low-passed DCM feedback ``−k (ξ_meas − ξ_ref)``;
- :meth:`Tracking.com_offsets`: the swing legs' CoP feed-forward
  (:mod:`steprot.plants.wholebody.compensation`) over a period's IK steps;
- :meth:`Tracking.sensed_com`: what both read of the CoM, the sensed state or, when it is not
  the simulator's truth, the CoM observer's estimate from it and the soles' measured CoP
  (``[sensing] prediction = "cop"``) or the commanded motion
  (:mod:`steprot.plants.wholebody.observer`), with the DCM low-pass ``[sensing]
  dcm_filter_s`` while the observer runs.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from steprot.mpc.settings import MPCSettings
from steprot.plants.mujoco.robot import SIDES
from steprot.plants.mujoco.world import World
from steprot.plants.wholebody.compensation import SwingFeedforward
from steprot.plants.wholebody.estimator import SensedCom, sole_cop
from steprot.plants.wholebody.feedback import partial_state, stop_fade
from steprot.plants.wholebody.observer import ComObserver
from steprot.plants.wholebody.settings import WalkSettings
from steprot.plants.wholebody.stand import com_reference
from steprot.plants.wholebody.state import WalkState


class Tracking:
    """The CoM side of the whole-body plant (module docstring).

    Args:
        world: The MuJoCo world.
        mpc_settings: The MPC's settings (robot, τ).
        settings: Whole-body settings.
        base: The robot's base body id (its subtree CoM is the robot's).
        dt: The IK period [s].
        n_ik: IK steps per MPC period.
        sensed: The CoM state the controller gets (:mod:`~.estimator`).
    """

    def __init__(
        self,
        world: World,
        mpc_settings: MPCSettings,
        settings: WalkSettings,
        *,
        base: int,
        dt: float,
        n_ik: int,
        sensed: SensedCom,
    ):
        self.world, self.mpc_settings, self.settings = world, mpc_settings, settings
        self.base, self.n_ik, self.dt = base, n_ik, dt
        self.sensed = sensed
        self.feedforward = SwingFeedforward(
            settings.tracking.swing_compensation,
            mpc_settings.robot.omega,
            dt * np.arange(1, n_ik + 1),
        )

    @property
    def sensed(self) -> SensedCom:
        """The CoM state the controller gets; setting it (a fresh walk) resets the observer."""
        return self._sensed

    @sensed.setter
    def sensed(self, sensed: SensedCom) -> None:
        self._sensed = sensed
        self.observer: ComObserver | None = None
        self._measured = 0  # the sensed records the observer has taken
        self.dcm_alpha: float | None = None  # the walk's DCM filter
        # The CoPs measured with the sensed records, as old as the record handed on.
        self._cops: deque[np.ndarray | None] = deque(maxlen=sensed.delay_steps + 1)
        s = sensed.sensing
        if s.filtered:
            sigma_p, sigma_v = s.measurement_noise
            omega = self.mpc_settings.robot.omega if s.prediction == "cop" else None
            self.observer = ComObserver(
                self.dt, sensed.delay_steps, s.process_noise_mps2, sigma_p, sigma_v, omega=omega
            )
            self.dcm_alpha = self.dt / (s.dcm_filter_s + self.dt)
            ids = self.world.robot.sole_geom_ids(self.world.model)
            self._soles = {g: side for side, g in ids.items()}

    def sensed_com(self) -> np.ndarray:
        """(2, 2) the CoM position [m] and velocity [m/s] the controller acts on now.

        The sensed state as it comes, or, with the observer, its estimate from every record
        so far and the commanded motion.
        """
        sensed = self._sensed
        if self.observer is None:
            return sensed.read(self.world.model, self.world.data)
        if sensed.count > self._measured:
            if self.observer.pendulum is not None:  # the world is as at the record
                self._cops.append(sole_cop(self.world.model, self.world.data, self._soles))
            self.observer.measure(
                sensed.read(self.world.model, self.world.data),
                self._cops[0] if self._cops else None,
            )
            self._measured = sensed.count
        sensed.last = self.observer.estimate()
        return sensed.last.copy()

    def com(self) -> np.ndarray:
        """(2,) the robot's true CoM [m] (what a walk is judged by, not what it senses)."""
        return self.world.data.subtree_com[self.base, :2].copy()

    def mpc_state(self, state: WalkState) -> np.ndarray:
        """(2, 3) the CoM state the MPC starts from now; records the capture-point error."""
        r = self.mpc_settings.robot
        x = np.zeros((2, 3))
        x[:, :2] = self.sensed_com().T
        x[:, :2] -= state.offset_now.T  # the pendulum's state: without the swing feed-forward
        x[:, 2] = (r.gravity / r.com_height) * (x[:, 0] - state.p_cop)
        state.capture_error, state.stumbled = 0.0, False
        state.x_sensed = x.copy()
        if state.x_nominal is not None:
            tr = self.settings.tracking
            fed = partial_state(
                state.x_nominal, x, tr.state_feedback, tr.state_feedback_limit, r.omega
            )
            state.capture_error = fed.capture_error
            state.stumbled = fed.capture_error > tr.state_feedback_limit
            x = fed.state
        state.x_mpc = x
        return x

    def com_target(
        self,
        state: WalkState,
        x_start: np.ndarray,
        jerk: np.ndarray,
        c_ik0: np.ndarray,
        tl: float,
        offset: np.ndarray,
    ) -> np.ndarray:
        """(3,) IK CoM target ``tl`` into the period: reference increments plus DCM feedback.

        ``offset`` (2, 2) is the swing feed-forward's (Δc, Δċ) at that time, part of the
        reference the DCM feedback compares with.
        """
        tr, stop = self.settings.tracking, self.settings.stop
        h = self.mpc_settings.robot.com_height
        x_ref = com_reference(x_start, jerk, state.stand, state.t_stand, tl)
        x_ref[:, :2] += offset.T
        p_world_com = np.array([*(x_ref[:, 0] + c_ik0), h])
        if state.stand is not None:
            gain = stop.dcm_gain * stop_fade(state.t_stand + tl, stop.full_gain_time, stop.dcm_fade)
        else:
            gain = tr.dcm_gain
        if gain > 0.0 or state.dcm.gain > 0.0:
            # Low-passed: the measured velocity's high-frequency content makes the feet creep
            # on the floor (stick-slip) when fed back unfiltered.
            p_world_com[:2] += state.dcm.update(self.dcm_error(x_ref), gain, alpha=self.dcm_alpha)
        if self.observer is not None:
            self.sensed_com()  # the observer takes the last step's record before this command
            self.observer.command(x_ref[:, 1])
        return p_world_com

    def dcm_error(self, x_ref: np.ndarray) -> np.ndarray:
        """Sensed minus reference divergent component of motion ξ = c + ċ/ω [m], (2,)."""
        omega = self.mpc_settings.robot.omega
        c = self.sensed_com()
        xi = c[0] + c[1] / omega
        return xi - (x_ref[:, 0] + x_ref[:, 1] / omega)

    def com_offsets(self, state: WalkState, start: float) -> np.ndarray:
        """(n_ik, 2, 2) the swing feed-forward's (Δc, Δċ) at the period's IK steps."""
        gain = self.settings.tracking.swing_compensation
        offsets = np.zeros((self.n_ik, 2, 2))
        if gain <= 0.0:
            return offsets
        feet = []
        for side in SIDES:
            moves = list(state.moves[side])
            for move in (state.current_move, state.next_move):
                if move is not None and move[0] is side:
                    moves.append(move[1])
            rest = moves[0].path[0] if moves else state.landed[side][:2]
            feet.append((rest, moves))
        offsets[:, 0], offsets[:, 1] = self.feedforward.offsets(start, feet)
        state.offset_now = offsets[-1].copy()
        return offsets
