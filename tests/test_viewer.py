"""The browser viewer: data layer without a browser, then a real Chromium.

The browser tests drive Debian's /usr/bin/chromium with Playwright (never
``playwright install``); SwiftShader renders WebGL, so the environment map and shadows are
off (``ViewerSettings.lite``) and renders are small. They skip when Chromium is missing,
except where ``STEPROT_REQUIRE_BROWSER=1`` (``.ci/run`` sets it), where they fail.
"""

from __future__ import annotations

import dataclasses
import io
import math
import os
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import pytest
from PIL import Image
from robot_fixtures import TALOS

from steprot.errors import ConfigError
from steprot.mpc.settings import MPCSettings
from steprot.plants.wholebody.log import WalkLog
from steprot.plants.wholebody.profile import walk_robot
from steprot.plants.wholebody.session import WalkCase, WalkRunner, case_from_scenario
from steprot.scenario import load_scenario
from steprot.viewer import ViewerUnavailable, require_viewer
from steprot.viewer.frames import SceneGeometry
from steprot.viewer.recording import load_recording
from steprot.viewer.server import ViewerSettings

CHROMIUM = Path("/usr/bin/chromium")
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-quic",
]


def require_chromium(path: Path) -> None:
    """Skip the test when Chromium is missing, or fail it where ``STEPROT_REQUIRE_BROWSER=1``."""
    if path.exists():
        return
    if os.environ.get("STEPROT_REQUIRE_BROWSER") == "1":
        pytest.fail(
            f"{path} is missing and STEPROT_REQUIRE_BROWSER=1: install it with "
            "`apt-get install -y chromium` (.ci/run does)"
        )
    pytest.skip(f"{path} is not installed (apt-get install chromium)")


def wait_for(condition: Callable[[], Any], timeout: float, what: str) -> Any:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = condition()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def crowd_case(duration: float) -> WalkCase:
    scenario = load_scenario("scenario_a")
    case = case_from_scenario(scenario, crowd_id=2)
    return dataclasses.replace(case, duration=duration, speed=0.3)


# -- without a browser ---------------------------------------------------------------------
def test_missing_viser_says_how_to_install(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setitem(sys.modules, "viser", None)  # import viser -> ImportError
    with pytest.raises(ViewerUnavailable, match=r'pip install "steprot\[viewer\]"'):
        require_viewer()
    from steprot.cli import main

    assert main(["walk", "--viewer", "--duration", "0.8"]) == 2
    assert 'pip install "steprot[viewer]"' in capsys.readouterr().err
    assert main(["view", "missing.npz"]) == 2


def test_robot_pose_matches_mujoco(talos_world_model: mujoco.MjModel) -> None:
    from scipy.spatial.transform import Rotation

    from steprot.viewer.robot import QposMap, load_robot_urdf

    model = talos_world_model
    data = mujoco.MjData(model)
    rng = np.random.default_rng(3)
    data.qpos[7:] = rng.uniform(-0.3, 0.3, model.nq - 7)
    data.qpos[:3] = [0.4, -0.2, 1.0]
    data.qpos[3:7] = Rotation.from_euler("xyz", [0.1, -0.2, 0.7]).as_quat(scalar_first=True)
    mujoco.mj_forward(model, data)
    urdf = load_robot_urdf(TALOS)
    qmap = QposMap(urdf.actuated_joint_names, TALOS)
    urdf.update_cfg(qmap.configuration(data.qpos))
    p, wxyz = qmap.base(data.qpos)
    T_world_base = np.eye(4)
    T_world_base[:3, :3] = Rotation.from_quat(wxyz, scalar_first=True).as_matrix()
    T_world_base[:3, 3] = p
    for body in ("leg_left_6_link", "leg_right_6_link", "arm_left_7_link", "head_2_link"):
        T = T_world_base @ urdf.get_transform(body, "base_link")
        np.testing.assert_allclose(T[:3, 3], data.xpos[model.body(body).id], atol=1e-9)


@pytest.fixture(scope="module")
def walk_log(tmp_path_factory: pytest.TempPathFactory, walk_runner: WalkRunner) -> Path:
    log = WalkLog()
    result = walk_runner.run(crowd_case(1.6), observers=[log])
    return log.save(tmp_path_factory.mktemp("runs") / "walk.npz", result)


@pytest.fixture(scope="module")
def reduced_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from steprot.campaign.execute import RunTask, execute_run
    from steprot.campaign.records import RunKey

    scenario = dataclasses.replace(load_scenario("scenario_a"), duration=4.0)
    out = execute_run(RunTask(scenario, RunKey("safe", 30.0, 1, 0), keep_trajectory=True))
    assert out.trajectory is not None
    path = tmp_path_factory.mktemp("runs") / "reduced.npz"
    path.write_bytes(out.trajectory.to_bytes())
    return path


def test_walk_log_frames(walk_log: Path) -> None:
    rec = load_recording(walk_log)
    assert rec.kind == "walk" and rec.full_robot
    with np.load(walk_log) as a:
        i = len(a["t"]) // 2
        frame = rec.frame(i)
        np.testing.assert_array_equal(frame.robot.qpos, a["qpos"][i])  # type: ignore[union-attr]
        assert frame.pedestrians.shape == a["pedestrians"].shape[1:]
        assert len(frame.planned) == 2
        assert len(rec.frame_at(rec.times[-1]).executed) == 1 + len(a["step_t"])


def test_reduced_run_frames(reduced_run: Path) -> None:
    rec = load_recording(reduced_run)
    assert rec.kind == "reduced" and not rec.full_robot
    with np.load(reduced_run) as a:
        geometry = rec.geometry
        assert geometry.reduced_foot == tuple(a["reduced_foot_size"])
        assert geometry.com_box[1] == pytest.approx(float(a["reduced_stride_width"]))
        last = rec.frame(len(rec.times) - 1)
        np.testing.assert_allclose(last.com[:2], a["com"][-1])
        assert last.com[2] == pytest.approx(float(a["com_height"]))
        assert len(last.executed) == int(a["support"][-1]) + 1
    counts = [len(rec.frame(i).executed) for i in range(len(rec.times))]
    assert counts == sorted(counts) and counts[-1] > counts[0]


def test_bad_run_files_are_rejected(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="does not exist"):
        load_recording(tmp_path / "none.npz")
    other = tmp_path / "other.npz"
    np.savez(other, x=np.zeros(3))
    with pytest.raises(ConfigError, match="neither a whole-body log"):
        load_recording(other)


def test_scene_geometry_uses_reduced_sizes() -> None:
    settings = MPCSettings(robot=walk_robot(), dtheta=math.radians(30.0))
    g = SceneGeometry.from_settings(settings)
    c = math.cos(math.radians(15.0))
    assert g.reduced_foot == pytest.approx(settings.reduced_foot)
    assert g.com_box == pytest.approx(
        (settings.robot.stride_length * c, settings.reduced_stride_width)
    )
    sqp = SceneGeometry.from_settings(dataclasses.replace(settings, method="sqp"))
    assert sqp.com_box == (settings.robot.stride_length, settings.robot.stride_width)


def _logged_walk(path: Path, *argv: str) -> Path:
    """``steprot walk --crowd none ARGV --log PATH`` (no crowd: a short, cheap walk)."""
    from steprot.cli import main

    assert main(["walk", "--crowd", "none", *argv, "--log", str(path)]) == 0
    return path


@pytest.fixture(scope="module")
def pushed_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A walk pushed forward by 0.3 m/s at t = 3 s (0.1 s long), logged to the push's hold."""
    path = tmp_path_factory.mktemp("runs") / "pushed.npz"
    return _logged_walk(path, "--duration", "3.8", "--push", "3:0.3:0")


@pytest.fixture(scope="module")
def noisy_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A walk whose controller reads the CoM with noise (5 mm, 0.02 m/s)."""
    path = tmp_path_factory.mktemp("runs") / "noisy.npz"
    return _logged_walk(path, "--duration", "1.0", "--noise", "0.005,0.02")


def _scene_server() -> Any:
    from steprot.viewer.server import start_server

    return start_server(ViewerSettings.lite(port=0))


def test_the_log_carries_each_push(pushed_log: Path) -> None:
    """The push of ``--push 3:0.3:0``: its time, length, Δv, impulse, force and body, and the
    force the base really received, at the IK steps it acted in and no other."""
    from steprot.plants.wholebody.log import LOG_FORMAT
    from steprot.viewer.recording import WALK_FORMAT, WALK_VERSION

    a = np.load(pushed_log)
    assert str(a["format"]) == LOG_FORMAT == f"{WALK_FORMAT}{WALK_VERSION}"
    np.testing.assert_array_equal(a["push_t"], [3.0])
    np.testing.assert_array_equal(a["push_duration"], [0.1])
    np.testing.assert_array_equal(a["push_dv"], [[0.3, 0.0]])
    assert str(a["push_body"]) == "base_link"
    mass = float(a["mass_kg"])
    assert mass == pytest.approx(90.27, abs=0.01)  # Talos, no payload
    np.testing.assert_allclose(a["push_impulse"], [[0.3 * mass, 0.0]], rtol=1e-12)
    np.testing.assert_allclose(a["push_force"], [[0.3 * mass / 0.1, 0.0]], rtol=1e-9)
    # The base's external force, per IK step (10 ms, its last 2 ms physics step): the push
    # acts in the physics steps that start in [3.0, 3.1), so in the IK steps ending at
    # 3.01 ... 3.10, and there it is the logged force.
    pushed = np.abs(a["base_force"]).sum(axis=1) > 0.0
    np.testing.assert_allclose(a["t"][pushed], 3.01 + 0.01 * np.arange(10), atol=1e-9)
    np.testing.assert_allclose(a["base_force"][pushed, :2], np.repeat(a["push_force"], 10, 0))
    assert bool(a["sensing_truth"]) and str(a["sensing_estimator"]) == "simulator"
    np.testing.assert_array_equal(a["sensing_noise"], [0.0, 0.0])


def test_the_scene_draws_the_push_while_it_acts_and_half_a_second_after(
    pushed_log: Path,
) -> None:
    from steprot.viewer.frames import PUSH_HOLD
    from steprot.viewer.replay import layers_legend
    from steprot.viewer.scene import PUSH_SCALE, WalkScene
    from steprot.viewer.server import stop_server

    rec = load_recording(pushed_log)
    assert rec.has_pushes and rec.push_count == 1 and not rec.has_estimate
    assert "1 push, magenta arrows" in layers_legend(rec)
    server = _scene_server()
    try:
        scene = WalkScene(server, rec.geometry, full_robot=False)
        seen = []
        for i in range(len(rec.times)):  # every IK step (10 ms) of the walk
            frame = rec.frame(i)
            scene.update(frame)
            shown = bool(scene.pushes) and scene.pushes[0][0].visible
            seen.append((frame.time, shown, len(frame.pushes)))
            if frame.time < 3.0 - 1e-6:  # before the push, no arrow node at all
                assert "/pushes/p0" not in scene.node_names, frame.time
        times = np.array([t for t, shown, _ in seen if shown])
        assert times.min() == pytest.approx(3.0, abs=1e-6)
        assert times.max() == pytest.approx(3.0 + 0.1 + PUSH_HOLD - 0.01, abs=1e-6)
        assert len(times) == round((0.1 + PUSH_HOLD) / 0.01)  # no gap
        assert all(n == int(shown) for _, shown, n in seen)
        assert rec.times[-1] > 3.7 and not scene.pushes[0][0].visible  # gone after the hold

        # While it acts: an arrow ending at the base, along Δv, PUSH_SCALE m per m/s.
        acting = rec.frame_at(3.05)
        assert acting.pushes[0].acting and not rec.frame_at(3.3).pushes[0].acting
        scene.update(acting)
        arrow, label = scene.pushes[0]
        assert arrow.visible and label.visible and label.text == "push 0.30 m/s"
        head = acting.robot.qpos[:3]  # type: ignore[union-attr]
        expected = [[head - PUSH_SCALE * np.array([0.3, 0.0, 0.0]), head]]
        np.testing.assert_allclose(arrow.points, expected, atol=1e-6)
        scene.show_pushes = False  # the "Pushes" layer off
        scene.update(acting)
        assert not arrow.visible
    finally:
        stop_server(server)


def test_the_speed_chart_marks_the_push(pushed_log: Path, walk_log: Path) -> None:
    """A marker ‖Δv‖ at the MPC step the push started in, and none without a push."""
    from steprot.viewer.plots import recording_plots

    speed = recording_plots(load_recording(pushed_log))["speed"]
    marker = speed.line("push ‖Δv‖")
    assert marker.points
    hit = np.flatnonzero(np.isfinite(marker.values))
    assert len(hit) == 1 and speed.times[hit[0]] == pytest.approx(3.0)
    assert marker.values[hit[0]] == pytest.approx(0.3)
    unpushed = recording_plots(load_recording(walk_log))["speed"]
    assert "push ‖Δv‖" not in [line.label for line in unpushed.lines]


def test_the_estimated_com_is_drawn_only_when_the_controller_used_one(
    noisy_log: Path, walk_log: Path
) -> None:
    from steprot.viewer.scene import WalkScene
    from steprot.viewer.server import stop_server

    noisy, exact = load_recording(noisy_log), load_recording(walk_log)
    assert noisy.has_estimate and not exact.has_estimate
    a = np.load(noisy_log)
    assert not bool(a["sensing_truth"])
    np.testing.assert_array_equal(a["sensing_noise"], [0.005, 0.02])
    server = _scene_server()
    try:
        scene = WalkScene(server, exact.geometry, full_robot=False)
        for i in range(0, len(exact.times), 10):
            frame = exact.frame(i)
            assert frame.com_estimated is None
            scene.update(frame)
        assert not any(n.startswith("/estimate") for n in scene.node_names)  # defaults

        scene = WalkScene(server, noisy.geometry, full_robot=False)
        i = len(noisy.times) // 2
        frame = noisy.frame(i)
        np.testing.assert_array_equal(frame.com_estimated, a["com_sensed"][i, 0])  # type: ignore[arg-type]
        assert np.linalg.norm(frame.com_estimated - frame.com[:2]) > 0.0  # type: ignore[operator]
        scene.update(frame)
        for node in ("com", "ground", "true_ground", "label"):
            assert f"/estimate/{node}" in scene.node_names, node
        nodes = scene.estimate
        assert nodes["group"].visible
        off = np.linalg.norm(frame.com_estimated - frame.com[:2])  # type: ignore[operator]
        assert nodes["label"].text == f"CoM estimate {1e3 * off:.1f} mm off"
        np.testing.assert_allclose(nodes["com"].position, [*frame.com_estimated, frame.com[2]])  # type: ignore[misc]
        np.testing.assert_allclose(nodes["true_ground"].position, [*frame.com[:2], 0.0])
        scene.show_estimate = False  # the "Estimated CoM" layer off
        scene.update(frame)
        assert not nodes["group"].visible
    finally:
        stop_server(server)


def test_older_and_newer_walk_logs(tmp_path: Path) -> None:
    """A log from before pushes were logged opens, with none shown and the legend saying
    why; a log of a newer format is refused with what to do."""
    from steprot.viewer.replay import layers_legend

    old = load_recording(Path(__file__).parent / "data" / "old_walk.npz")
    assert not old.has_pushes and old.push_count == 0 and not old.has_estimate
    assert all(old.frame(i).pushes == () for i in range(0, len(old.times), 25))
    assert "not recorded" in layers_legend(old)
    with np.load(Path(__file__).parent / "data" / "old_walk.npz") as data:
        arrays = {k: data[k] for k in data.files}
    newer = tmp_path / "newer.npz"
    np.savez(newer, **{**arrays, "format": np.array("steprot-walk/3")})
    with pytest.raises(ConfigError, match=r"'steprot-walk/3'.*update steprot"):
        load_recording(newer)


def test_a_missing_browser_fails_only_where_required(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    missing = tmp_path / "chromium"
    monkeypatch.setenv("STEPROT_REQUIRE_BROWSER", "1")
    with pytest.raises(pytest.fail.Exception, match="STEPROT_REQUIRE_BROWSER=1"):
        require_chromium(missing)
    monkeypatch.setenv("STEPROT_REQUIRE_BROWSER", "0")
    with pytest.raises(pytest.skip.Exception, match="not installed"):
        require_chromium(missing)
    monkeypatch.delenv("STEPROT_REQUIRE_BROWSER")
    monkeypatch.setenv("CI", "true")  # CI alone does not require it: .ci/run says so
    with pytest.raises(pytest.skip.Exception):
        require_chromium(missing)


# -- in Chromium ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def browser(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Any]:
    """One headless Chromium context for the module."""
    require_chromium(CHROMIUM)
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        context = p.chromium.launch_persistent_context(
            str(tmp_path_factory.mktemp("chromium-profile")),
            executable_path=str(CHROMIUM),
            headless=True,
            args=FLAGS,
            viewport={"width": 640, "height": 480},
        )
        yield context
        context.close()


def render(client: Any) -> np.ndarray:
    return np.asarray(client.get_render(height=120, width=160), dtype=float)


def chart_pixels(page: Any, count: int, timeout: float = 20.0) -> dict[str, np.ndarray]:
    """Screenshots of the page's uPlot charts by title, once ``count`` of them are drawn."""
    charts = page.locator(".uplot")
    wait_for(lambda: charts.count() >= count, timeout, f"{count} charts on the page")
    shots = {}
    for i in range(charts.count()):
        chart = charts.nth(i)
        title = chart.locator(".u-title").inner_text()
        image = Image.open(io.BytesIO(chart.locator("canvas").screenshot())).convert("RGB")
        shots[title] = np.asarray(image, dtype=float)
    return shots


def colour_count(pixels: np.ndarray, colour: str) -> int:
    """Pixels within an RGB distance of 40 of a ``#rrggbb`` colour."""
    rgb = np.array([int(colour[i : i + 2], 16) for i in (1, 3, 5)], dtype=float)
    return int((np.linalg.norm(pixels - rgb, axis=-1) < 40.0).sum())


def assert_charts_drawn(page: Any, plots: dict[str, Any], keys: tuple[str, ...]) -> None:
    """The page draws a chart per key, and in it the colour of its first line with data."""
    shots = chart_pixels(page, len(plots))
    assert set(shots) == {chart.title for chart in plots.values()}
    for key in keys:
        chart = plots[key]
        line = next(x for x in chart.lines if np.isfinite(x.values).any())
        drawn = colour_count(shots[chart.title], line.color)
        # A line draws 100-300 such pixels here; an empty chart up to 14 (antialiased grid).
        assert drawn > 60, (key, line.label, drawn)


def _live_viewer(walk_runner: WalkRunner, duration: float) -> Any:
    """A lite live viewer of scenario A's crowd 2 for ``duration`` seconds, on a free port."""
    from steprot.viewer.live import LiveViewer

    scenario = load_scenario("scenario_a")
    return LiveViewer(
        crowd_case(duration),
        crowd_spec=scenario.crowd,
        seed=scenario.seed,
        crowd_id=2,
        settings=ViewerSettings.lite(port=0),
        runner=walk_runner,
    )


def test_live_view_in_browser(browser: Any, walk_runner: WalkRunner) -> None:
    viewer = _live_viewer(walk_runner, 20.0)
    thread = threading.Thread(target=viewer.run, daemon=True)
    thread.start()
    page = browser.new_page()
    try:
        page.goto(f"http://127.0.0.1:{viewer.port}")
        client = wait_for(
            lambda: next(iter(viewer.server.get_clients().values()), None),
            30.0,
            "the page to connect",
        )
        wait_for(lambda: viewer.sim_time > 0.5, 30.0, "the walk to start")
        page.get_by_text("Connected").wait_for(timeout=10_000)

        # The scene holds the robot, pedestrians and footsteps (server side) ...
        names = viewer.scene.node_names
        assert sum(n.startswith("/robot/") for n in names) > 30  # Talos' links and meshes
        for node in (
            "/pedestrians/p0",
            "/pedestrians/p0/safety",
            "/fov",
            "/plan/support",
            "/plan/support/com_box",
            "/plan/step0",
            "/plan/step0/lo",
            "/plan/step0/hi",
            "/plan/step1/reduced",
            "/plan/com",
            "/plan/cop",
            "/executed/s0",
        ):
            assert node in names, node
        assert viewer.scene.steps[0].ends[0].visible  # the interval's extreme rotations
        # Unpushed, reading the simulator's CoM: neither a push arrow nor an estimate.
        assert not any(n.startswith(("/pushes", "/estimate")) for n in names)

        # ... and pause round-trips: a click in the browser stops the sim clock.
        page.get_by_label("Play").click()
        wait_for(lambda: not viewer.controls.playing, 10.0, "the pause to reach the server")
        time.sleep(0.3)
        paused_at = viewer.sim_time
        time.sleep(1.0)
        assert viewer.sim_time == paused_at

        # The charts: paused, they hold the walk up to its latest MPC step, and the page
        # draws them (the line colours are in their canvases).
        from steprot.viewer.plots import walk_plots

        plots = walk_plots(viewer.log.arrays())
        for key, chart in plots.items():
            sent = viewer.plots.data(key)
            np.testing.assert_array_equal(sent[0], chart.times)
            for values, line in zip(sent[1:], chart.lines, strict=True):
                np.testing.assert_array_equal(values, line.values)
        assert plots["speed"].times[-1] == viewer.log.arrays()["mpc_t"][-1] > 0.3
        assert_charts_drawn(page, plots, ("speed", "foot_yaw", "pedestrian", "cop_margin"))
        page.get_by_role("button", name="Step").click()
        # One MPC step (0.1 s of sim), however slowly a loaded machine runs it; then it holds.
        wait_for(lambda: viewer.sim_time >= paused_at + 0.09, 20.0, "a single step")
        time.sleep(0.5)
        stepped = viewer.sim_time
        assert stepped == pytest.approx(paused_at + 0.1, abs=0.02)
        time.sleep(0.5)
        assert viewer.sim_time == stepped

        # The browser really draws them: the robot is there (non-blank pixels), and with the
        # robot hidden the footsteps seen from above show their colour and disappear when
        # their nodes are hidden.
        scene = viewer.scene
        x, y = (float(v) for v in scene.com.position[:2])
        client.camera.position = (x - 1.5, y - 1.5, 1.5)
        client.camera.look_at = (x, y, 0.6)
        time.sleep(0.5)
        assert render(client).std() > 10.0
        scene.robot.visible = False
        drawn = [n.drawn for n in scene.steps if n.drawn is not None]
        assert len(drawn) == 2
        # From 0.8 m above the middle of the two planned steps, so both are in view wherever the
        # walk was paused (they lie up to ≈ 0.5 m apart).
        x = 0.5 * (drawn[0].x + drawn[1].x)
        y = 0.5 * (drawn[0].y + drawn[1].y)
        client.camera.position = (x, y - 0.05, 0.8)
        client.camera.look_at = (x, y, 0.0)
        time.sleep(0.5)
        shown = render(client)
        for nodes in [*scene.steps, scene.support]:
            nodes.box.visible = False
        time.sleep(0.5)
        hidden = render(client)
        # Planned footsteps are drawn (255, 140, 0), blended with the floor: count the pixels
        # that hiding them changed and that have an orange hue (R > G > B, R well above B).
        changed = np.linalg.norm(shown - hidden, axis=-1) > 30.0
        r, g, b = shown[..., 0], shown[..., 1], shown[..., 2]
        orange = changed & (r - b > 80.0) & (r >= g) & (g > b)
        assert orange.sum() > 40, orange.sum()  # 110-140 seen: two steps from 0.8 m up
        assert np.abs(shown - hidden).mean() > 1.0
    finally:
        page.close()
        viewer.close()
        thread.join(10.0)
    assert not thread.is_alive()


def test_exported_html_plays_from_file(browser: Any, walk_log: Path, tmp_path: Path) -> None:
    from steprot.viewer.export import export_html

    out = export_html(
        load_recording(walk_log),
        tmp_path / "walk.html",
        settings=ViewerSettings.lite(replay_fps=10.0),
    )
    assert out.stat().st_size > 100_000
    page = browser.new_page()
    try:
        page.goto(out.as_uri())
        page.wait_for_selector("canvas", timeout=20_000)

        def playback_time() -> float:
            values = [
                float(v)
                for v in page.eval_on_selector_all(
                    "input[type=hidden]", "els => els.map(e => e.value)"
                )
                if v.replace(".", "", 1).isdigit()
            ]
            return values[0] if values else -1.0

        first = wait_for(lambda: playback_time() > 0.0, 30.0, "the playback to start")
        shot = page.locator("canvas").first.screenshot()
        wait_for(lambda: playback_time() > first, 20.0, "the playback to advance")
        pixels = np.asarray(Image.open(io.BytesIO(shot)).convert("RGB"), dtype=float)
        assert pixels.std() > 10.0
    finally:
        page.close()


@pytest.mark.parametrize("name", ["old_walk.npz", "old_reduced_run.npz"])
def test_replay_of_an_old_file_draws_its_charts(browser: Any, name: str) -> None:
    """``steprot view`` of a file from before the charts: all five drawn, causes included."""
    from steprot.viewer.plots import recording_plots
    from steprot.viewer.replay import ReplayViewer

    rec = load_recording(Path(__file__).parent / "data" / name)
    viewer = ReplayViewer(rec, ViewerSettings.lite(port=0))
    page = browser.new_page()
    try:
        page.set_viewport_size({"width": 640, "height": 1400})
        page.goto(f"http://127.0.0.1:{viewer.port}")
        page.get_by_text("Connected").wait_for(timeout=20_000)
        plots = recording_plots(rec)
        assert_charts_drawn(page, plots, ("speed", "foot_yaw", "pedestrian", "cop_margin"))
        if rec.kind == "reduced":  # no infeasible QP in that run, and a run saves no causes
            return
        # The one infeasible QP of that walk: its cause's marker (crossing, ≈ 28 pixels of a
        # colour no other chart draws).
        shots = chart_pixels(page, len(plots))
        crossing = plots["infeasible"].line("crossing")
        assert colour_count(shots[plots["infeasible"].title], crossing.color) > 15
        assert colour_count(shots[plots["speed"].title], crossing.color) == 0  # a control
    finally:
        page.close()
        viewer.close()


def test_the_browser_draws_the_push_arrow(browser: Any, pushed_log: Path) -> None:
    """Replayed at the push, seen from above with the robot hidden (the "Robot" layer), the
    page draws the arrow's magenta; unticking the "Pushes" layer removes every such pixel."""
    from steprot.viewer.replay import ReplayViewer

    rec = load_recording(pushed_log)
    viewer = ReplayViewer(rec, ViewerSettings.lite(port=0))
    viewer.play.value = False
    page = browser.new_page()
    try:
        page.goto(f"http://127.0.0.1:{viewer.port}")
        client = wait_for(
            lambda: next(iter(viewer.server.get_clients().values()), None),
            60.0,
            "the page to connect",
        )
        viewer.time.value = 3.05  # its on_update draws the frame
        wait_for(lambda: viewer.shown_time == 3.05, 10.0, "the push's frame")
        viewer.scene.layer_controls["robot"].value = False
        x, y, _ = rec.frame_at(3.05).robot.qpos[:3]  # type: ignore[union-attr]
        client.camera.position = (x - 0.3, y - 0.05, 2.0)  # above the arrow's middle
        client.camera.look_at = (x - 0.3, y, 0.0)

        def magenta(pixels: np.ndarray) -> int:
            """Pixels of the arrow's magenta, lit from above (no other node draws it)."""
            r, g, b = pixels[..., 0], pixels[..., 1], pixels[..., 2]
            return int(((r > 150.0) & (b > 150.0) & (g < 110.0)).sum())

        # Polled: a loaded machine's browser may take seconds to draw a change.
        def drawn() -> int:
            n = magenta(render(client))
            return n if n > 30 else 0

        assert wait_for(drawn, 30.0, "the arrow to be drawn") > 30  # 66 of 160 x 120 seen
        viewer.scene.layer_controls["pushes"].value = False
        wait_for(lambda: magenta(render(client)) == 0, 30.0, "the arrow to be removed")
    finally:
        page.close()
        viewer.close()


def test_live_controls_rebuild_the_walk(walk_runner: WalkRunner) -> None:
    viewer = _live_viewer(walk_runner, 3.0)
    viewer.controls.speed_slider.value = 4.0
    thread = threading.Thread(target=viewer.run, daemon=True)
    thread.start()
    try:
        wait_for(lambda: viewer.sim_time > -1.0, 20.0, "the first walk")
        from steprot.viewer.plots import CHARTS

        wait_for(lambda: len(viewer.plots.handles) == len(CHARTS), 20.0, "the live charts")
        first_crowd = viewer.case.crowd.initial.copy()  # type: ignore[union-attr]
        viewer.controls.method.value = "sqp"
        wait_for(
            lambda: viewer.walks == 2 and viewer.case.mpc.method == "sqp", 10.0, "the sqp walk"
        )
        viewer.controls.dtheta.value = 10.0
        wait_for(lambda: viewer.walks == 3, 10.0, "the Δθ = 10° walk")
        assert viewer.scene.geometry.reduced_foot == pytest.approx(viewer.case.mpc.reduced_foot)
        viewer.controls.new_seed_clicked()
        wait_for(lambda: viewer.walks == 4, 10.0, "the new-seed walk")
        assert int(viewer.controls.seed.value) == load_scenario("scenario_a").seed + 1
        assert not np.allclose(viewer.case.crowd.initial, first_crowd)  # type: ignore[union-attr]
    finally:
        viewer.close()
        thread.join(10.0)
    assert not thread.is_alive()


def test_infeasibility_causes_reach_the_log_and_the_scene(
    walk_runner: WalkRunner, tmp_path: Path
) -> None:
    """A pedestrian standing 0.35 m ahead, inside even the fallback's lowest distance (0.5 m):
    every QP is infeasible, the log says why, a replay frame carries it, and the scene shows
    it above the robot (and hides it when feasible)."""
    from steprot.crowd import Crowd
    from steprot.viewer.scene import WalkScene
    from steprot.viewer.server import start_server, stop_server

    blocked = dataclasses.replace(
        crowd_case(0.8), crowd=Crowd(np.array([[0.35, 0.05]]), np.zeros((1, 2)))
    )
    log = WalkLog()
    result = walk_runner.run(blocked, observers=[log])
    assert result.n_infeasible == result.n_qps and result.infeasible_causes["pedestrians"] >= 1
    rec = load_recording(log.save(tmp_path / "blocked.npz", result))
    frame = rec.frame(len(rec.times) - 1)
    assert "pedestrians" in frame.infeasible_causes
    # By how much: the log's least relaxation, 0 exactly where a QP was feasible (none here).
    arrays = np.load(tmp_path / "blocked.npz")
    assert (arrays["mpc_relaxation"] > 0.0).all() and frame.infeasible_by > 0.0
    assert result.loop.max_relaxation == pytest.approx(arrays["mpc_relaxation"].max())
    # What the steps executed instead: a relaxed plan (the fallback's lower distance or the
    # last resort's plan without pedestrians) wherever one exists, and each frame says which.
    assert result.loop.relaxed_plans >= result.loop.plans_without_pedestrians > 0
    alone = arrays["mpc_without_pedestrians"]
    for k in range(len(arrays["mpc_t"])):
        step = int(np.searchsorted(rec.times, arrays["mpc_t"][k]))  # a frame of that step
        if alone[k]:
            assert rec.frame(step).fallback == "plan without pedestrians"
        elif arrays["mpc_relaxed"][k]:
            assert rec.frame(step).fallback == "relaxed plan"
    server = start_server(ViewerSettings(port=0, environment_map=False, shadows=False))
    try:
        scene = WalkScene(server, rec.geometry, full_robot=False)
        scene.update(frame)
        assert scene.causes.visible and "pedestrians" in scene.causes.text
        assert f"by {1e3 * frame.infeasible_by:.1f} mm" in scene.causes.text
        assert scene.causes.text.endswith(f"→ {frame.fallback}") and frame.fallback
        scene.update(dataclasses.replace(frame, infeasible_causes=()))
        assert not scene.causes.visible
    finally:
        stop_server(server)


def test_the_qp_readout_says_how_far_from_feasible() -> None:
    """The live QP status names each family the least relaxation moves, with its amount."""
    from steprot.geometry.constraints import Side
    from steprot.mpc.controller import WalkingMPC
    from steprot.mpc.plan import Footstep
    from steprot.viewer.controls import Controls
    from steprot.viewer.server import start_server, stop_server

    state = np.zeros((2, 3))
    state[0, 1], state[1, 0] = 0.3, 0.05  # walking at 0.3 m/s, CoM 5 cm inside the foot
    foot = Footstep(np.zeros(2), 0.0, Side.RIGHT, (0.0, 0.0))
    plan = WalkingMPC(MPCSettings()).step(
        state,
        foot,
        0,
        (0.3, 0.0),
        pedestrian_positions=[[0.0, 0.05]],
        pedestrian_velocities=[[0.0, 0.0]],
    )  # a pedestrian on the CoM
    server = start_server(ViewerSettings(port=0, environment_map=False, shadows=False))
    try:
        controls = Controls(server, crowd_case(0.8), seed=0, on_rebuild=lambda: None)
        controls.show_readouts(0.0, plan, 1.0, None, 0.0, 1.0)
        text = controls.qp_status.value
        mm = 1e3 * plan.relaxation["pedestrians"]
        assert f"pedestrians {mm:.1f} mm" in text and "executing the" in text
    finally:
        stop_server(server)


def test_live_view_runs_a_scripted_walk_as_written(walk_runner: WalkRunner) -> None:
    """A scripted case ignores the reference sliders: set to 0 m/s, the script still walks.

    Pushed and sensing its CoM with noise, the live scene draws the push and the estimate.
    """
    from steprot.loop import Stand, Walk
    from steprot.loop.disturbances import Disturbances, Push
    from steprot.plants.wholebody.estimator import Sensing
    from steprot.viewer.live import LiveViewer

    case = dataclasses.replace(
        crowd_case(6.0),
        crowd=None,
        script=(Walk(2.4, (0.3, 0.0)), Stand(0.5)),
        disturbances=Disturbances(pushes=(Push(1.0, (0.2, 0.0)),)),
        sensing=Sensing(com_noise_m=0.001, com_velocity_noise_mps=0.005),
    )
    viewer = LiveViewer(case, settings=ViewerSettings.lite(port=0), runner=walk_runner)
    viewer.controls.speed_slider.value = 4.0
    viewer.controls.ref_speed.value = 0.0
    thread = threading.Thread(target=viewer.run, daemon=True)
    thread.start()
    try:
        status = wait_for(
            lambda: (
                viewer.controls.status.value.startswith("completed")
                and viewer.controls.status.value
            ),
            60.0,
            "the scripted walk to end",
        )
    finally:
        viewer.close()
        thread.join(10.0)
    distance = float(status.split(": ")[1].split(" m")[0])
    assert distance > 0.4, status  # 2.4 s at 0.3 m/s: it walked the script, not the slider
    names = viewer.scene.node_names
    assert "/pushes/p0" in names and "/estimate/com" in names


@pytest.fixture(scope="module")
def crossing_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One second of the circle crossing: ORCA pedestrians with goals, the robot's goal."""
    from steprot.cli import main

    path = tmp_path_factory.mktemp("runs") / "crossing.npz"
    argv = ["walk", "circle_crossing", "--crowd", "0", "--duration", "1.0", "--quiet"]
    assert main([*argv, "--log", str(path)]) == 0
    return path


def test_the_goals_and_the_walks_metrics_are_shown(crossing_log: Path, walk_log: Path) -> None:
    from steprot.crowd import crowd_for
    from steprot.viewer.replay import metrics_legend
    from steprot.viewer.scene import WalkScene
    from steprot.viewer.server import stop_server

    rec, plain = load_recording(crossing_log), load_recording(walk_log)
    scenario = load_scenario("circle_crossing")
    np.testing.assert_allclose(
        rec.pedestrian_goals, crowd_for(scenario.crowd, scenario.seed, 0).goals
    )
    np.testing.assert_array_equal(rec.robot_goal, [8.0, 0.0])
    legend = metrics_legend(rec)
    assert legend.startswith("Walk: pedestrians: orca, success no, contact no, goal not reached")
    assert plain.robot_goal is None and plain.pedestrian_goals.shape == (0, 2)
    for recording, expected in (
        (rec, ["/goals/robot", *(f"/goals/p{i}" for i in range(10))]),
        (plain, []),
    ):
        server = _scene_server()
        try:
            scene = WalkScene(server, recording.geometry, full_robot=False)
            scene.show_goals(recording.robot_goal, recording.pedestrian_goals)
            goals = [n for n in scene.node_names if n.startswith("/goals/")]
            assert sorted(goals) == sorted(expected)
        finally:
            stop_server(server)
