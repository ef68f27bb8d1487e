"""What the controller senses: the ``[sensing]`` table, the kinematic estimator, noise, delay,
and what it makes of it: the CoM observer."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path

import mujoco
import numpy as np
import pytest
from robot_fixtures import TALOS

from steprot.cli import main
from steprot.errors import ConfigError
from steprot.geometry.constraints import Side
from steprot.loop import Stand
from steprot.plants.wholebody.estimator import (
    KinematicEstimator,
    SensedCom,
    Sensing,
    make_estimator,
    noise_stream,
    sensing_from_table,
)
from steprot.plants.wholebody.log import WalkLog
from steprot.plants.wholebody.observer import ComObserver, pendulum, steady_gain
from steprot.plants.wholebody.profile import SensorNoise, sensor_noise, walk_mpc
from steprot.plants.wholebody.session import WalkCase, WalkRunner
from steprot.plants.wholebody.settings import WalkSettings


def _walk(runner: WalkRunner, sensing: Sensing, **changes: object) -> dict[str, np.ndarray]:
    case = WalkCase(mpc=walk_mpc(), walk=WalkSettings(), sensing=sensing, **changes)  # type: ignore[arg-type]
    log = WalkLog()
    result = runner.run(case, observers=[log])
    assert result.outcome.value == "completed", result.outcome
    return log.arrays(result)


def _errors(a: dict[str, np.ndarray]) -> tuple[float, float]:
    """Max planar error of the estimated CoM [m] and its 95th percentile velocity error."""
    position = np.linalg.norm(a["com_estimated"][:, 0] - a["com"][:, :2], axis=1)
    velocity = np.linalg.norm(a["com_estimated"][:, 1] - a["com_velocity"], axis=1)
    return float(position.max()), float(np.percentile(velocity, 95))


KINEMATIC = Sensing(estimator="kinematic")


def test_the_kinematic_estimate_is_millimetres_from_the_truth_walking(
    walk_runner: WalkRunner,
) -> None:
    """Walking straight at 0.3 m/s for 6 s: measured 3.4 mm at most, the velocity's 95th
    percentile 38 mm/s (the stance sole is not quite flat: it rolls on its edge)."""
    position, velocity = _errors(_walk(walk_runner, KINEMATIC, duration=6.0, speed=0.3))
    assert position < 0.005
    assert velocity < 0.06


def test_the_kinematic_estimate_is_millimetres_from_the_truth_standing(
    walk_runner: WalkRunner,
) -> None:
    """Standing on both feet for 2 s: measured 3.8 mm at most (a steady offset: the right
    sole, the stance one, is not quite where and how flat it landed), the velocity's 95th
    percentile 21 mm/s."""
    a = _walk(walk_runner, KINEMATIC, duration=2.0, speed=0.0, script=(Stand(2.0),))
    position, velocity = _errors(a)
    assert position < 0.005
    assert velocity < 0.04


class _Clock:
    """An estimator whose estimate is the number of calls so far."""

    def __init__(self) -> None:
        self.calls = 0

    def estimate(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        self.calls += 1
        return np.full((2, 2), float(self.calls))


def _reads(sensing: Sensing, key: tuple[int, ...], n: int = 200) -> np.ndarray:
    sensed = SensedCom(sensing, _Clock(), 0.01, key)
    out = []
    for _ in range(n):
        sensed.record(None, None)  # type: ignore[arg-type]
        out.append(sensed.read(None, None))  # type: ignore[arg-type]
    return np.array(out)


def test_a_delay_hands_back_the_estimate_that_many_ik_steps_old() -> None:
    reads = _reads(Sensing(delay_ms=30.0), (1, 2), n=10)
    assert reads[:4, 0, 0].tolist() == [1.0, 1.0, 1.0, 1.0]  # the oldest while fewer exist
    assert reads[3:, 0, 0].tolist() == (np.arange(4, 11) - 3.0).tolist()


def test_the_same_seed_gives_the_same_noise() -> None:
    sensing = Sensing(com_noise_m=0.005, com_velocity_noise_mps=0.02)
    key = noise_stream(9101, 3)
    first, again = _reads(sensing, key, 4000), _reads(sensing, key, 4000)
    np.testing.assert_array_equal(first, again)
    other = _reads(sensing, noise_stream(9101, 4), 4000)
    assert not np.array_equal(first, other)
    noise = first - np.arange(1, 4001)[:, None, None]
    assert noise[:, 0].std() == pytest.approx(0.005, rel=0.05)
    assert noise[:, 1].std() == pytest.approx(0.02, rel=0.05)
    assert abs(noise.mean()) < 1e-3


def test_the_walk_acts_on_the_delayed_estimate(walk_runner: WalkRunner) -> None:
    """With 30 ms, the DCM feedback of IK step m uses the estimate after step m − 4's physics
    (step m − 1's without delay: the IK runs before its step's physics)."""
    sensing = Sensing(delay_ms=30.0, com_noise_m=0.001, filter="none")
    a = _walk(walk_runner, sensing, duration=1.5, speed=0.3)
    np.testing.assert_array_equal(a["com_sensed"][4:], a["com_estimated"][:-4])
    assert np.abs(a["com_estimated"][:, 0] - a["com"][:, :2]).max() > 0.0  # noisy


def test_the_defaults_read_the_truth() -> None:
    assert Sensing().truth and sensing_from_table(None) == Sensing()
    assert not Sensing(delay_ms=10.0).truth
    assert not Sensing().filtered and Sensing(delay_ms=10.0).filtered
    assert not Sensing(delay_ms=10.0, filter="none").filtered
    # The truth's echo is what it was before the observer existed.
    assert list(Sensing().to_json()) == [
        "estimator",
        "delay_ms",
        "com_noise_m",
        "com_velocity_noise_mps",
    ]
    assert Sensing(com_noise_m=0.01).to_json()["filter"] == "kalman"
    assert Sensing(com_noise_m=0.01).to_json()["contact"] == "force"
    assert Sensing(com_noise_m=0.01).to_json()["prediction"] == "cop"


BAD_TABLES = [
    ("[sensing]\nestimator = 'oracle'\n", "sensing.estimator = 'oracle' is not one of"),
    ("[sensing]\ndelay_ms = -1.0\n", "sensing.delay_ms"),
    ("[sensing]\ncom_noise_m = -0.1\n", "sensing.com_noise_m"),
    ("[sensing]\nlag = 1\n", "sensing"),
    ("[sensing]\nfilter = 'median'\n", "sensing.filter = 'median' is not one of kalman, none"),
    ("[sensing]\nprocess_noise_mps2 = 0.0\n", "sensing.process_noise_mps2"),
    ("[sensing]\ndcm_filter_s = -0.1\n", "sensing.dcm_filter_s"),
    ("[sensing]\ncontact = 'both'\n", "sensing.contact = 'both' is not one of force, stance"),
    ("[sensing]\nprediction = 'lqr'\n", "sensing.prediction = 'lqr' is not one of cop, command"),
]


@pytest.mark.parametrize(("table", "message"), BAD_TABLES)
def test_bad_sensing_tables_are_one_line_and_nothing_runs(
    table: str, message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "s.toml"
    path.write_text("duration = 1.0\n" + table)
    status = main(["walk", str(path), "--crowd", "none"])
    err = capsys.readouterr()
    assert status == 2
    (line,) = [line for line in err.err.splitlines() if line.strip()]
    assert message in line, line
    assert err.out == ""


BAD_FLAGS = [
    (["--estimator", "oracle"], "--estimator: sensing.estimator = 'oracle' is not one of"),
    (["--noise", "0.1"], "argument --noise: '0.1' is not SIGMA_P,SIGMA_V"),
    (["--noise=-0.1,0.02"], "argument --noise: '-0.1,0.02' is not SIGMA_P,SIGMA_V"),
    (["--noise", "-0.1,0.02"], "argument --noise: '-0.1,0.02' is not SIGMA_P,SIGMA_V"),
    (["--delay", "-5"], "argument --delay: -5 is invalid"),
    (["--noise", "a,b"], "argument --noise: 'a,b' is not SIGMA_P,SIGMA_V"),
    (["--delay=-5"], "argument --delay: -5 is invalid"),
]


@pytest.mark.parametrize(("argv", "message"), BAD_FLAGS, ids=[" ".join(a) for a, _ in BAD_FLAGS])
def test_bad_sensing_flags_are_one_line_and_nothing_runs(
    argv: list[str], message: str, walk_error: Callable[[list[str]], str]
) -> None:
    line = walk_error(argv)
    assert message in line, line


def test_a_bad_value_raises_a_config_error() -> None:
    with pytest.raises(ConfigError, match="sensing.com_velocity_noise_mps"):
        sensing_from_table({"com_velocity_noise_mps": -1.0})


def test_the_model_has_the_base_imu() -> None:
    model = TALOS.load_model()
    site = model.site(TALOS.names.imu_site)
    assert int(site.bodyid[0]) == model.body(TALOS.names.base_body).id
    for kind, name in TALOS.imu_sensors.items():
        assert int(model.sensor(name).type[0]) == int(kind)


def _standing_estimate(noise: SensorNoise, key: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """The kinematic estimate at the stand keyframe, right foot stance, and the truth."""
    model = TALOS.load_model()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, TALOS.stand_keyframe(model))
    mujoco.mj_forward(model, data)
    mujoco.mj_subtreeVel(model, data)
    base = model.body(TALOS.names.base_body).id
    site = model.site(TALOS.foot_frames[Side.RIGHT]).id
    landed = np.array([*data.site_xpos[site, :2], 0.0])
    estimator = KinematicEstimator(
        model, base, lambda: (Side.RIGHT, landed), noise, key, robot=TALOS
    )
    truth = np.array([data.subtree_com[base, :2], data.subtree_linvel[base, :2]])
    return estimator.estimate(model, data), truth


def test_the_sensors_noise_is_seeded_and_reaches_the_estimate() -> None:
    exact, truth = _standing_estimate(SensorNoise(), (1, 2))
    np.testing.assert_allclose(exact, truth, atol=1e-9)  # the keyframe's soles are flat
    noise = SensorNoise(imu_orientation_rad=0.01, encoder_rad=0.001, encoder_velocity_radps=0.01)
    noisy, _ = _standing_estimate(noise, (1, 2))
    again, _ = _standing_estimate(noise, (1, 2))
    other, _ = _standing_estimate(noise, (1, 3))
    np.testing.assert_array_equal(noisy, again)
    assert not np.array_equal(noisy, other)
    assert 1e-4 < np.abs(noisy[0] - truth[0]).max() < 0.05  # 10 mrad at ~0.9 m: centimetres


def test_the_sensors_table_is_read_and_checked(tmp_path: Path) -> None:
    assert sensor_noise() == SensorNoise()  # robots/talos/wholebody.toml: noise-free
    bad = tmp_path / "wholebody.toml"
    bad.write_text("[sensors]\ngyro_radps = -1.0\n")
    with pytest.raises(ConfigError, match="sensors.gyro_radps"):
        sensor_noise(path=bad)


# -- the controller's CoM observer ----------------------------------------------------------
DT = 0.01


def _pendulum_like(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A CoM swaying like a walk (0.6 Hz, 4 cm) while moving forward: (n, 2, 2) states
    after each step and the (n, 2) commanded velocities, with 0.5 m/s² of unmodelled
    acceleration on top of the commanded one."""
    t = DT * np.arange(1, n + 1)
    v_cmd = np.stack([0.3 + 0.0 * t, 0.04 * 2 * np.pi * 0.6 * np.cos(2 * np.pi * 0.6 * t)], 1)
    x = np.zeros((n, 2, 2))
    state = np.array([[0.0, 0.0], v_cmd[0]])
    previous = v_cmd[0]
    for k in range(n):
        a = (v_cmd[k] - previous) / DT + 0.5 * rng.standard_normal(2)
        previous = v_cmd[k]
        state = np.array([state[0] + DT * state[1] + 0.5 * DT * DT * a, state[1] + DT * a])
        x[k] = state
    return x, v_cmd


def _observe(
    x: np.ndarray, v_cmd: np.ndarray, z: np.ndarray, delay: int, sigma: tuple[float, float]
) -> np.ndarray:
    """(n, 2, 2) the observer's estimates, the measurement of step k being z[k]."""
    observer = ComObserver(DT, delay, 1.5, *sigma)
    observer.measure(z[0])
    out = np.zeros_like(x)
    for k in range(len(x)):
        observer.command(v_cmd[k])
        observer.measure(z[k])
        out[k] = observer.estimate()
    return out


def _rms(e: np.ndarray) -> np.ndarray:
    """(2,) rms planar error of the position and of the velocity."""
    return np.sqrt((np.linalg.norm(e, axis=2) ** 2).mean(axis=0))


def test_the_observer_is_closer_to_the_truth_than_the_noisy_measurement() -> None:
    rng = np.random.default_rng(1)
    x, v_cmd = _pendulum_like(2000, rng)
    sigma = np.array([[0.005], [0.02]])
    z = x + sigma * rng.standard_normal(x.shape)
    raw = _rms(z - x)
    filtered = _rms(_observe(x, v_cmd, z, 0, (0.005, 0.02)) - x)
    assert filtered[0] < 0.5 * raw[0]  # measured 0.2
    assert filtered[1] < 0.7 * raw[1]  # measured 0.61


def test_a_compensated_delay_is_closer_to_the_truth_than_the_delayed_measurement() -> None:
    """Measurements 10 IK steps old, nearly noise-free: the estimate propagated through the
    commands since is much closer to the state now than the old measurement."""
    rng = np.random.default_rng(2)
    x, v_cmd = _pendulum_like(1000, rng)
    delay = 10
    z = np.concatenate([np.repeat(x[:1], delay, axis=0), x[:-delay]])  # z[k] = x[k - delay]
    z = z + np.array([[1e-4], [1e-3]]) * rng.standard_normal(z.shape)
    raw = _rms((z - x)[delay:])
    compensated = _rms((_observe(x, v_cmd, z, delay, (1e-4, 1e-3)) - x)[delay:])
    assert compensated[0] < 0.2 * raw[0]
    assert compensated[1] < 0.5 * raw[1]


def test_without_noise_the_gain_trusts_the_measurement() -> None:
    np.testing.assert_array_equal(steady_gain(DT, 1.5, 0.0, 0.0), np.eye(2))
    K = steady_gain(DT, 1.5, 0.005, 0.02)
    assert 0.0 < K[0, 0] < 1.0 and 0.0 < K[1, 1] < 1.0


def test_a_sensed_walk_with_the_observer_walks_straight(walk_runner: WalkRunner) -> None:
    """Kinematic estimator, 5 mm / 0.02 m/s noise, 10 ms delay, 0.3 m/s straight for 6 s:
    no fall, 7 steps landed; the CoM the controller acted on is closer to the truth than the
    raw estimate (position rms 4.2 against 7.1 mm; 4.3 predicting on the commanded motion,
    4.4 on it holding the support foot alone), and
    the robot sways so little that the raw estimate's velocity stays within 0.05 m/s rms of
    the truth (measured 0.032 either way, the noise's own 0.028 included; with
    ``filter = "none"`` and the support foot alone the walk sways and it is 0.079)."""
    sensing = Sensing(
        estimator="kinematic", delay_ms=10.0, com_noise_m=0.005, com_velocity_noise_mps=0.02
    )
    case = WalkCase(mpc=walk_mpc(), walk=WalkSettings(), sensing=sensing, duration=6.0, speed=0.3)
    log = WalkLog()
    result = walk_runner.run(case, observers=[log])
    assert result.outcome.value == "completed", result.outcome
    assert len(result.landings) >= 6
    a = log.arrays(result)
    acted = np.linalg.norm(a["com_sensed"][:, 0] - a["com"][:, :2], axis=1)
    raw = np.linalg.norm(a["com_estimated"][:, 0] - a["com"][:, :2], axis=1)
    assert np.sqrt((acted**2).mean()) < 0.8 * np.sqrt((raw**2).mean())
    raw_velocity = np.linalg.norm(a["com_estimated"][:, 1] - a["com_velocity"], axis=1)
    assert np.sqrt((raw_velocity**2).mean()) < 0.05


# -- the force-weighted leg odometry --------------------------------------------------------
class _BothOdometries:
    """The plant's force-weighted estimator, with the support-foot one run on the same
    states: the errors of each against the simulator's CoM velocity [m/s]."""

    def __init__(self, force: KinematicEstimator) -> None:
        self.force = force
        self.stance = KinematicEstimator(
            force.model, force.base, force.stance, force.noise, robot=TALOS, contact="stance"
        )
        self.errors: dict[str, list[float]] = {"force": [], "stance": []}

    def estimate(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        mujoco.mj_subtreeVel(model, data)
        truth = data.subtree_linvel[self.force.base, :2].copy()
        stance = self.stance.estimate(model, data)
        force = self.force.estimate(model, data)
        for name, x in (("force", force), ("stance", stance)):
            self.errors[name].append(float(np.linalg.norm(x[1] - truth)))
        return force


def test_weighting_the_feet_by_their_load_cuts_the_velocity_error(
    walk_runner: WalkRunner, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Kinematic estimator, 5 mm / 0.02 m/s noise, 10 ms delay, 0.4 m/s straight for 8 s,
    the observer on the commanded motion: on the same states, the feet held still in
    proportion to their soles' normal force give a CoM velocity closer to the truth than the
    support foot alone, at the touchdowns above all, where the landing foot still slides and
    the other one lifts off (measured p95 18.1 against 28.0 mm/s, p99 0.069 against 0.090
    m/s, median 4.7 against 4.8 mm/s. The single worst sample, at the first landing, is the
    force-weighted one's, 0.207 against 0.158 m/s, with the waist turning against the legs'
    yaw momentum; with the waist held it was 0.150 against 0.171.) The walk keeps the 0.1 s
    DCM low-pass these figures were measured with: with the default 0.03 s the feet slide
    more and both odometries are further off (p95 36.7 against 37.5 mm/s, median 8.1
    against 8.2, worst 0.117 against 0.159 m/s; docs/sensing.md)."""
    from steprot.plants.wholebody import plant

    made: list[_BothOdometries] = []

    def both(*args: object, **kwargs: object) -> object:
        estimator = make_estimator(*args, **kwargs)  # type: ignore[arg-type]
        if isinstance(estimator, KinematicEstimator):
            made.append(_BothOdometries(estimator))
            return made[-1]
        return estimator

    monkeypatch.setattr(plant, "make_estimator", both)
    sensing = Sensing(
        estimator="kinematic",
        delay_ms=10.0,
        com_noise_m=0.005,
        com_velocity_noise_mps=0.02,
        prediction="command",
        dcm_filter_s=0.1,
    )
    _walk(walk_runner, sensing, duration=8.0, speed=0.4)
    errors = {k: np.array(v) for k, v in made[-1].errors.items()}
    p95 = {k: float(np.percentile(v, 95)) for k, v in errors.items()}
    assert p95["force"] < 0.02
    assert p95["force"] < 0.75 * p95["stance"]
    assert np.percentile(errors["force"], 99) < np.percentile(errors["stance"], 99)


# -- the observer on the pendulum -----------------------------------------------------------
OMEGA = float(np.sqrt(9.81 / 0.8))


def _pendulum_walk(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A CoM on the pendulum, its CoP a sway (3 cm at 0.6 Hz) about the capture point so
    that it stays bounded, with 0.5 m/s² of unmodelled acceleration: (n, 2, 2) states after
    each step and the (n, 2) CoPs of the steps."""
    A, b = pendulum(DT, OMEGA)
    G = np.array([0.5 * DT * DT, DT])
    x, cop = np.zeros((n, 2, 2)), np.zeros((n, 2))
    state = np.zeros((2, 2))
    for k in range(n):
        sway = 0.03 * np.sin(2 * np.pi * 0.6 * DT * k + np.array([0.0, np.pi / 2]))
        cop[k] = state[0] + state[1] / OMEGA + sway
        state = A @ state + np.outer(b, cop[k]) + np.outer(G, 0.5 * rng.standard_normal(2))
        x[k] = state
    return x, cop


def test_the_observer_on_the_measured_cop_follows_the_pendulum() -> None:
    """Noisy measurements (5 mm, 0.02 m/s) of a CoM on the pendulum, nothing commanded: the
    observer predicting with the measured CoP is much closer to the truth than the
    measurement (measured 0.26 / 0.61 of its rms position / velocity error)."""
    rng = np.random.default_rng(3)
    x, cop = _pendulum_walk(800, rng)
    z = x + np.array([[0.005], [0.02]]) * rng.standard_normal(x.shape)
    observer = ComObserver(DT, 0, 1.5, 0.005, 0.02, omega=OMEGA)
    out = np.zeros_like(x)
    for k in range(len(x)):
        observer.command(np.zeros(2))
        observer.measure(z[k], cop[k])
        out[k] = observer.estimate()
    raw, filtered = _rms(z - x), _rms(out - x)
    assert filtered[0] < 0.5 * raw[0]
    assert filtered[1] < 0.7 * raw[1]


def _acted_xi_error(runner: WalkRunner, sensing: Sensing) -> float:
    """Rms planar error [m] of the capture point ξ = c + ċ/ω the controller acted on."""
    a = _walk(runner, sensing, duration=8.0, speed=0.4)
    xi = a["com"][:, :2] + a["com_velocity"] / OMEGA
    acted = a["com_sensed"][:, 0] + a["com_sensed"][:, 1] / OMEGA
    return float(np.sqrt((np.linalg.norm(acted - xi, axis=1) ** 2).mean()))


def test_the_pendulum_observer_hands_the_dcm_feedback_a_closer_capture_point(
    walk_runner: WalkRunner,
) -> None:
    """Kinematic estimator, 5 mm / 0.02 m/s noise, 10 ms delay, 0.4 m/s straight for 8 s:
    the capture point the DCM feedback acts on is closer to the truth when the observer
    predicts on the pendulum with the measured CoP than with the commanded motion (measured
    9.2 against 10.5 mm rms)."""
    sensing = Sensing(
        estimator="kinematic", delay_ms=10.0, com_noise_m=0.005, com_velocity_noise_mps=0.02
    )
    cop = _acted_xi_error(walk_runner, sensing)
    command = _acted_xi_error(walk_runner, dataclasses.replace(sensing, prediction="command"))
    assert cop < 0.95 * command
