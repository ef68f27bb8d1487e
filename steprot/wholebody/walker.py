"""The whole-body walking loop: MPC at 10 Hz, Placo IK at 100-500 Hz, MuJoCo at 500 Hz.

Feedback (issue 4: open-loop tracking of this gait falls at 0.4 m steps). Every MPC step:

- the MPC is re-initialised from the **measured** CoM state: position and velocity of
  Talos' subtree CoM from MuJoCo, acceleration from the LIPM relation
  ``c̈ = (g/h)(c − p)`` with ``p`` the CoP the executed plan predicted for now (the CoP stays
  continuous and the CoM error goes into the acceleration, as the pendulum says);
- the support foot given to the MPC is the **measured** pose of the landed sole, taken at the
  step boundary, so landing errors are planned around instead of accumulating.

Between MPC steps the CoM reference is the plan's jerk integrated exactly from the state the
plan started at. A DCM term (``WalkSettings.dcm_gain``, ``stop_dcm_gain`` while stopping)
moves the IK's CoM target against the low-passed error of the measured capture point at the
IK rate, proportionally: the MPC's partial state feedback alone lets single-support errors
grow with the pendulum's unstable mode (``e^{ωt}``, ≈ ×4 in half a step).

Gait timing is the MPC's (0.8 s steps). The swing foot leaves the floor ``double_support/2``
after a step boundary and lands ``double_support/2`` before the next one, following
:class:`~steprot.wholebody.swing.SwingTrajectory` from its landed pose to the plan's next
footstep (updated every MPC step, as the plan moves it). When the MPC is infeasible the
robot keeps executing the last feasible plan (as :mod:`steprot.sim.reduced`); when that is
used up it stands on both feet with the CoM at the plan's capture point.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable

import mujoco
import numpy as np
import numpy.typing as npt

from steprot.errors import SolverError
from steprot.geometry.constraints import Side
from steprot.geometry.rotation import wrap_angle
from steprot.mpc.controller import WalkingMPC
from steprot.mpc.model import cop
from steprot.mpc.plan import Footstep, Plan
from steprot.mpc.settings import MPCSettings
from steprot.sim import talos
from steprot.sim.reduced import Crowd
from steprot.sim.world import World
from steprot.wholebody.checks import Monitor, site_pose
from steprot.wholebody.execution import (
    Execution,
    reference,
    stop_on_both_feet,
    swing_to,
)
from steprot.wholebody.feedback import DcmFeedback, stop_fade
from steprot.wholebody.ik import WholeBodyIK
from steprot.wholebody.log import WalkLog
from steprot.wholebody.result import LandedStep, WalkOutcome, WalkResult, WalkTally
from steprot.wholebody.settings import WalkSettings
from steprot.wholebody.stand import (
    StopTrajectory,
)
from steprot.wholebody.swing import SwingTrajectory, mean_yaw, pose_matrix

logger = logging.getLogger(__name__)

Reference = Callable[[float], npt.ArrayLike]
Disturbance = Callable[[mujoco.MjData, float], None]
FrameCallback = Callable[[mujoco.MjData, float], None]


class Walker:
    """Walks Talos in a :class:`~steprot.sim.world.World` with the walking MPC.

    Args:
        world: The MuJoCo world (its data is reset by :meth:`run`).
        mpc_settings: MPC settings; its robot should be the Talos profile.
        settings: Whole-body settings.
        ik: A whole-body IK to reuse (it is re-initialised by :meth:`run`).
    """

    def __init__(
        self,
        world: World,
        mpc_settings: MPCSettings,
        settings: WalkSettings | None = None,
        *,
        ik: WholeBodyIK | None = None,
    ):
        self.world = world
        self.mpc = WalkingMPC(mpc_settings)
        self.settings = settings or WalkSettings()
        model = world.model
        self.joint_names = talos.actuated_joint_names(model)
        self.qpos_idx = talos.joint_qpos_indices(model, self.joint_names)
        self.ik = ik or WholeBodyIK(actuated_joint_names=self.joint_names)
        self.base = model.body(talos.BASE_BODY).id
        self.sites = {s: model.site(talos.FOOT_FRAMES[s]).id for s in talos.SIDES}
        # Read-only views of the running walk for observers (the browser viewer's on_frame):
        # the latest MPC plan and the checks monitor; None before the first MPC step.
        self.last_plan: Plan | None = None
        self.monitor: Monitor | None = None

    # -- measurement ---------------------------------------------------------------------------
    def _com_state(self, p_world_cop: np.ndarray, a_plan: np.ndarray) -> np.ndarray:
        """Measured (2, 3) CoM state.

        Position from MuJoCo, velocity low-passed (:meth:`_filter_velocity`), acceleration
        from the LIPM with the executed plan's CoP, or the plan's own acceleration.
        """
        r = self.mpc.settings.robot
        x = np.zeros((2, 3))
        x[:, 0] = self.world.data.subtree_com[self.base, :2]
        x[:, 1] = self._velocity
        if self.settings.acceleration == "lipm":
            x[:, 2] = (r.gravity / r.com_height) * (x[:, 0] - p_world_cop)
        else:
            x[:, 2] = a_plan
        return x

    def _filter_velocity(self, dt: float, *, tick: bool) -> None:
        """First-order low-pass of the measured CoM velocity (time constant in settings).

        Without a filter the velocity is only measured at MPC steps (``tick``).
        """
        tc = self.settings.velocity_filter
        if tc == 0.0 and not tick:
            return
        mujoco.mj_subtreeVel(self.world.model, self.world.data)
        v = self.world.data.subtree_linvel[self.base, :2]
        if tc == 0.0:
            self._velocity = v.copy()
        else:
            self._velocity += (dt / (tc + dt)) * (v - self._velocity)

    def _sole(self, side: str) -> np.ndarray:
        return site_pose(self.world.data, self.sites[side])

    # -- setup ---------------------------------------------------------------------------------
    def _start(self, settle: float, on_frame: FrameCallback | None) -> dict[str, np.ndarray]:
        """Stand with the right sole centre at the origin, CoM lowered to h over it.

        The right sole at the origin is the reduced runs' initial support.
        """
        model, data = self.world.model, self.world.data
        self.world.reset()
        data.qpos[:2] -= data.site_xpos[self.sites["right"], :2]
        mujoco.mj_forward(model, data)
        ik = self.ik
        ik.set_state(data.qpos[:7], data.qpos[self.qpos_idx])
        ik.set_posture(data.qpos[self.qpos_idx])
        feet = {s: self._sole(s) for s in talos.SIDES}
        c0 = data.subtree_com[self.base].copy()
        # Inside the right foot's CoM box (lateral [0, W], eq. 10) by a margin, so that
        # the first QP is feasible from the measured state.
        inward = self.settings.start_offset * (feet["left"][:2] - feet["right"][:2])
        inward /= np.linalg.norm(feet["left"][:2] - feet["right"][:2])
        c1 = np.array([*(feet["right"][:2] + inward), self.mpc.settings.robot.com_height])
        dt = 1.0 / self.settings.ik_rate
        n = int(round(settle / dt))
        for m in range(n):
            phi = min(1.0, (m + 1) / (0.6 * n))  # move over 60 % of the time, then hold
            s = phi**3 * (10.0 - 15.0 * phi + 6.0 * phi**2)
            self._ik_step(feet, c0 + s * (c1 - c0), dt)
            data.ctrl[:] = self._q_target
            for _ in range(self.settings.physics_per_ik):
                mujoco.mj_step(model, data)
            if on_frame is not None:
                on_frame(data, (m + 1) * dt - settle)
        return feet

    def _ik_step(
        self,
        targets: dict[str, np.ndarray],
        p_world_com: np.ndarray,
        dt: float,
        swing: tuple[str, np.ndarray] | None = None,
    ) -> None:
        T = {s: pose_matrix(p[0], p[1], 0.0, p[2]) for s, p in targets.items()}
        if swing is not None:
            T[swing[0]] = swing[1]
        self._solve(T, p_world_com, dt)

    def _solve(self, T: dict[str, np.ndarray], p_world_com: np.ndarray, dt: float) -> None:
        """One IK step to the sole frames ``T`` (by side) and the CoM target."""
        T_left, T_right = T["left"], T["right"]
        yaw_trunk = mean_yaw(
            math.atan2(T_left[1, 0], T_left[0, 0]), math.atan2(T_right[1, 0], T_right[0, 0])
        )
        self._q_target = self.ik.solve(T_left, T_right, p_world_com, yaw_trunk, dt)

    # -- the loop ------------------------------------------------------------------------------
    def run(
        self,
        duration: float,
        reference_velocity: npt.ArrayLike | Reference = (0.5, 0.0),
        crowd: Crowd | None = None,
        *,
        settle: float = 2.0,
        disturbance: Disturbance | None = None,
        on_frame: FrameCallback | None = None,
        log: WalkLog | None = None,
    ) -> WalkResult:
        """Walk for ``duration`` seconds (after a ``settle`` period standing).

        Args:
            duration: Walking time [s] (whole MPC steps).
            reference_velocity: ``ċ_ref`` [m/s], constant (2,) or a function of time [s].
            crowd: Pedestrians (mocap cylinders; the world needs as many), or ``None``.
            settle: Time to lower the CoM to h over the right foot before walking [s].
            disturbance: Called before every physics step with ``(data, t)``, e.g. to push.
            on_frame: Called after every IK step with ``(data, t)`` (video); t < 0 settling.
            log: Filled with the time series when given.

        Returns:
            The :class:`WalkResult`; a fall or an IK failure ends the walk early.
        """
        st, ws = self.mpc.settings, self.settings
        r, tau, S = st.robot, st.sampling_time, st.samples_per_step
        model, data = self.world.model, self.world.data
        if callable(reference_velocity):
            ref_fn: Reference = reference_velocity
        else:
            constant = np.asarray(reference_velocity, dtype=float)

            def ref_fn(_t: float) -> np.ndarray:
                return constant

        k_ped = 0 if crowd is None else crowd.velocities.shape[0]
        if crowd is not None:
            self.world.set_pedestrian_xy(crowd.positions(0.0))
        self.mpc.reset()
        self.last_plan, self.monitor = None, None
        if log is not None:
            log.describe(st)
        wall0, cpu0 = time.perf_counter(), time.process_time()
        landed = self._start(settle, on_frame)  # frozen landed poses, by side name
        monitor = Monitor(
            model,
            crossing_gap=ws.crossing_gap,
            fall_height=ws.fall_height,
            saturation_margin=ws.saturation_margin,
        )
        self.monitor = monitor
        support = Footstep(
            landed["right"][:2].copy(),
            float(landed["right"][2]),
            Side.RIGHT,
            (float(landed["right"][2]),) * 2,
        )
        blend: dict[str, np.ndarray] = {}  # side -> correction still to blend into its target
        phase, execution = 0, Execution()
        stopping = False  # the executed fallback has no step left
        stand: StopTrajectory | None = None  # stopping on both feet, see stand.py
        t_stand = 0.0
        p_cop = data.subtree_com[self.base, :2].copy()
        a_plan = np.zeros(2)
        x_nominal: np.ndarray | None = None  # the executed plan's state for now
        mujoco.mj_subtreeVel(model, data)
        self._velocity = data.subtree_linvel[self.base, :2].copy()
        dt, n_ik = 1.0 / ws.ik_rate, int(round(tau * ws.ik_rate))
        n_phys = ws.physics_per_ik
        ff_gain, kp = ws.compliance_feedforward, model.actuator_gainprm[:, 0]
        ff_alpha = dt / (ws.compliance_filter + dt)
        tau_filtered = data.actuator_force.copy()
        dcm = DcmFeedback(dt, ws.dcm_filter)  # correction of the IK's CoM target
        hold = ws.capture_time + ws.stop_dcm_hold * ws.stand_time  # full stop gain until then
        half_ds, swing_time = 0.5 * ws.double_support, st.step_duration - ws.double_support
        tally = WalkTally([p_cop.copy()])
        outcome, event = WalkOutcome.COMPLETED, ""
        n_ticks = int(round(duration / tau))
        t = t1 = 0.0
        for k in range(n_ticks):
            # Rounded as in the reduced loop: times are exact decimals (no 3.9000000000000004).
            t, t1 = round(k * tau, 9), round((k + 1) * tau, 9)
            x_meas = x_measured = self._com_state(p_cop, a_plan)
            if x_nominal is not None:  # partial state feedback (1: measured, 0: nominal)
                x_meas = x_nominal + ws.state_feedback * (x_meas - x_nominal)
            peds = np.zeros((0, 2)) if crowd is None else crowd.positions(t)
            plan = self.mpc.step(
                x_meas,
                support,
                phase,
                np.asarray(ref_fn(t), float),
                pedestrian_positions=peds,
                pedestrian_velocities=None if crowd is None else crowd.velocities,
                time_s=t,
            )
            self.last_plan = plan
            tally.count(plan)
            if plan.feasible:
                execution, stopping, stand = Execution(plan, 0), False, None
            else:
                execution.offset += 1
            x_start, jerk, nxt = execution.command(x_meas, phase, st)
            # A fallback out of steps: both feet stay down, the CoM follows the plan to its
            # end, then glides to rest over the last foot (stand.py).
            stopping = stopping or nxt is None
            nxt = None if stopping else nxt
            if stopping and stand is None:
                x_stop = x_measured if ws.stop_from_measured else x_start
                stand, t_stand = stop_on_both_feet(x_stop, landed, support, r.omega, ws), 0.0
            if stand is not None:
                x_start = stand.state(t_stand)
            x_end = reference(x_start, jerk, stand, t_stand, tau)
            p_cop, a_plan, x_nominal = cop(x_end, r.com_height, r.gravity), x_end[:, 2], x_end
            swing: SwingTrajectory | None = None
            swing_side = ""
            if nxt is not None:
                swing_side, swing = swing_to(nxt, landed, swing_time, ws)
            # The plan's CoM motion is applied as increments to the IK's own CoM: the IK
            # target never jumps to the measured CoM, which sags behind it under load
            # (servo compliance), so the sag is not integrated into the reference.
            c_ik0 = self.ik.p_world_com()[:2] - x_start[:, 0]
            # The DCM correction stays proportional: the IK's CoM carries the last one, which
            # must not be integrated into the target.
            c_ik0 -= dcm.offset
            T_landed: dict[str, np.ndarray] | None = None
            for m in range(n_ik):
                tl = (m + 1) * dt
                x_ref = reference(x_start, jerk, stand, t_stand, tl)
                p_world_com = np.array([*(x_ref[:, 0] + c_ik0), r.com_height])
                if stand is not None:
                    gain = ws.stop_dcm_gain * stop_fade(t_stand + tl, hold, ws.stop_dcm_fade)
                else:
                    gain = ws.dcm_gain
                if gain > 0.0 or dcm.gain > 0.0:
                    # Low-passed: the measured velocity's high-frequency content makes the
                    # feet creep on the floor (stick-slip) when fed back unfiltered.
                    p_world_com[:2] += dcm.update(self._dcm_error(x_ref), gain)
                if blend:  # landing error blended in over the double support
                    w = min(1.0, tl / tau)
                    targets = {
                        side: pose - (1.0 - w) * blend[side] if side in blend else pose
                        for side, pose in landed.items()
                    }
                    T_feet = {
                        side: pose_matrix(p[0], p[1], 0.0, p[2]) for side, p in targets.items()
                    }
                else:  # the landed poses are frozen during this MPC step: built once
                    targets = landed
                    T_feet = (
                        T_landed
                        if T_landed is not None
                        else {
                            side: pose_matrix(p[0], p[1], 0.0, p[2]) for side, p in landed.items()
                        }
                    )
                    T_landed = T_feet
                T_swing = None
                if swing is not None:
                    t_swing = min(max(phase * tau + tl - half_ds, 0.0), swing_time)
                    T_swing = (swing_side, swing.T_world_swing(t_swing))
                    T_feet = {**T_feet, swing_side: T_swing[1]}
                try:
                    self._solve(T_feet, p_world_com, dt)
                except SolverError:
                    try:  # a target moved faster than the joint velocity limits allow
                        self.ik.solver.enable_velocity_limits(False)
                        self._solve(T_feet, p_world_com, dt)
                    except SolverError as e:
                        outcome, event = WalkOutcome.IK_FAILED, f"t={t + tl:.2f} s: {e}"
                        break
                    finally:
                        self.ik.solver.enable_velocity_limits(self.ik.settings.velocity_limits)
                tally.ik_ms.append(1e3 * self.ik.last_solve_time)
                if crowd is not None and on_frame is not None:
                    # Pedestrians are visual only (contype 0): moved every IK tick only for
                    # an observer, else once per MPC step (below).
                    self.world.set_pedestrian_xy(crowd.positions(t + tl))
                q_from = data.ctrl.copy()
                dq = self._q_target - q_from
                if ff_gain > 0.0:  # servo compliance compensation (WalkSettings)
                    dq += ff_gain * tau_filtered / kp
                for j in range(n_phys):
                    # Servo targets ramp linearly between IK solutions (first-order hold).
                    np.add(q_from, ((j + 1) / n_phys) * dq, out=data.ctrl)
                    if disturbance is not None:
                        lag = (n_phys - 1 - j) * model.opt.timestep
                        disturbance(data, t + tl - lag)
                    mujoco.mj_step(model, data)
                    monitor.after_physics(data, t + tl)
                monitor.after_ik(data)
                if ff_gain > 0.0:
                    tau_filtered += ff_alpha * (data.actuator_force - tau_filtered)
                self._filter_velocity(dt, tick=m == n_ik - 1)
                if log is not None:
                    log.sample(t + tl, data, p_world_com, targets, T_swing, self.base)
                if on_frame is not None:
                    on_frame(data, t + tl)
                if monitor.fell:
                    break
            blend = {}
            if crowd is not None and on_frame is None:
                self.world.set_pedestrian_xy(crowd.positions(t1))
            if k_ped:
                c_now = data.subtree_com[self.base, :2]
                dist = np.linalg.norm(crowd.positions(t1) - c_now, axis=1)  # type: ignore[union-attr]
                tally.min_ped = min(tally.min_ped, float(dist.min()))
                tally.close.update(int(i) for i in np.flatnonzero(dist < st.safety_distance))
            tally.com_path.append(data.subtree_com[self.base, :2].copy())
            if log is not None:
                log.tick(t, x_meas, plan, peds)
            if monitor.fell:
                outcome, event = WalkOutcome.FELL, monitor.fall_reason
            if outcome is not WalkOutcome.COMPLETED:
                break
            if stopping:  # the MPC resumes from the last foot as from a walk's start
                phase = 0
                t_stand += tau if stand is not None else 0.0
                continue
            phase += 1
            if phase == S:
                phase = 0
                if nxt is not None:
                    measured = self._sole(swing_side)
                    planned = np.array([*nxt.position, nxt.yaw])
                    change = float(wrap_angle(measured[2] - support.yaw))
                    tally.steps.append(LandedStep(t1, nxt.side, planned, measured, change))
                    blend[swing_side] = measured - planned
                    landed[swing_side] = measured
                    support = Footstep(
                        measured[:2].copy(), float(measured[2]), nxt.side, (float(measured[2]),) * 2
                    )
        wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
        walked = t1 if outcome is WalkOutcome.COMPLETED else t
        result = tally.result(
            outcome, event, walked, monitor, settings=ws, wall=wall, cpu=cpu, settle=settle
        )
        logger.info(
            "walk %s after %.1f s: %d steps, %.2f m",
            outcome.value,
            walked,
            len(result.steps),
            result.distance_m,
        )
        return result

    def _dcm_error(self, x_ref: np.ndarray) -> np.ndarray:
        """Measured minus reference divergent component of motion ξ = c + ċ/ω [m], (2,)."""
        data = self.world.data
        mujoco.mj_subtreeVel(self.world.model, data)
        omega = self.mpc.settings.robot.omega
        xi = data.subtree_com[self.base, :2] + data.subtree_linvel[self.base, :2] / omega
        return xi - (x_ref[:, 0] + x_ref[:, 1] / omega)
