"""The viser scene of a walk, drawn from :class:`~steprot.viewer.frames.SceneFrame` s.

Node names (stable, tests look them up in the server's scene):

==============================  ==========================================================
``/robot``                      Talos' meshes (base pose; ViserUrdf joint frames below)
``/com``                        CoM point (the whole robot in a reduced run)
``/pedestrians/p<i>``           pedestrian cylinder; ``.../safety``: its safety disc ``D``
``/fov``                        field of view: circle of radius ``R`` around the CoM
``/plan/step<j>``               planned footstep j (filled), ``.../lo`` and ``.../hi``:
                                outlines at the two ends of its rotation interval,
                                ``.../reduced``: the reduced foot (safe region of the CoP)
``/plan/support``               support foot, ``.../reduced`` and ``.../com_box`` (CoM box)
``/plan/com``, ``/plan/cop``    CoM and CoP previews over the horizon
``/executed/s<k>``              footsteps stood on; ``/trail``: the CoM path
``/pushes/p<j>``                the j-th push shown: an arrow ending at the base, along
                                Δv, :data:`PUSH_SCALE` m long per m/s; ``.../label``: its Δv
``/estimate``                   the CoM the controller acted on, made at the first frame
                                that carries one: ``/estimate/com`` (wireframe sphere),
                                ``/estimate/ground`` and ``/estimate/true_ground``: the
                                ground projections of it and of the true CoM (rings),
                                ``/estimate/label``: their distance
``/goals/robot``                the walk's goal (a green cross on the floor), when it has one
``/goals/p<i>``                 pedestrian i's goal (a grey cross), when the crowd has goals
==============================  ==========================================================

:meth:`WalkScene.add_layer_controls` adds a "Layers" folder that shows or hides the robot,
the pushes and the estimated CoM.

Feet and discs are nodes posed by their parent, so a frame mostly sends poses.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from steprot.viewer.frames import (
    FootView,
    PushView,
    SceneFrame,
    SceneGeometry,
    com_box_centre,
    yaw_quaternion,
)

logger = logging.getLogger(__name__)

PLANNED_RGB = (255, 140, 0)
SUPPORT_RGB = (40, 90, 220)
EXECUTED_RGB = (90, 160, 90)
INTERVAL_RGB = ((200, 30, 30), (30, 30, 200))  # θ_lo, θ_hi
SAFE_RGB = (0, 170, 170)
COM_RGB = (220, 20, 60)
GOAL_RGB = (40, 170, 60)
"""The walk's goal."""
PEDESTRIAN_GOAL_RGB = (120, 120, 120)
"""A pedestrian's goal."""
COP_RGB = (120, 40, 160)
PEDESTRIAN_RGB = (150, 150, 175)
DISC_RGB = (255, 200, 0)
PUSH_RGB = (255, 0, 255)
ESTIMATE_RGB = (0, 200, 255)
ESTIMATE_RADIUS = 0.07  # [m] the estimate's wireframe sphere and both ground rings
PUSH_SCALE = 2.0
"""Length of a push arrow per m/s of its Δv [m / (m/s)]: a 0.3 m/s push is 0.6 m long."""
Z_FOOT = 0.006  # [m] feet drawn as thin boxes lying on the floor
Z_LINE = 0.015  # [m] outlines and previews just above them


def rectangle_outline(
    length: float, width: float, *, z: float = 0.0, centre: tuple[float, float] = (0.0, 0.0)
) -> np.ndarray:
    """Segments of a rectangle's outline, shape (4, 2, 3) [m]."""
    hl, hw = 0.5 * length, 0.5 * width
    c = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]]) + np.asarray(centre)
    pts = np.column_stack([c, np.full(4, z)])
    return np.stack([pts, np.roll(pts, -1, axis=0)], axis=1)


def polyline(points: np.ndarray, z: float) -> np.ndarray:
    """Segments joining consecutive ground points, shape (P - 1, 2, 3) [m]."""
    p = np.column_stack([np.asarray(points, float).reshape(-1, 2), np.full(len(points), z)])
    if len(p) < 2:
        p = np.vstack([p, p]) if len(p) else np.zeros((2, 3))
    return np.stack([p[:-1], p[1:]], axis=1)


def circle(radius: float, *, z: float = 0.0, segments: int = 72) -> np.ndarray:
    """Segments of a circle around the origin, shape (segments, 2, 3) [m]."""
    a = np.linspace(0.0, 2.0 * math.pi, segments + 1)
    p = np.column_stack([radius * np.cos(a), radius * np.sin(a), np.full(a.size, z)])
    return np.stack([p[:-1], p[1:]], axis=1)


@dataclass
class _FootNodes:
    """The nodes of one drawn footstep."""

    box: Any
    reduced: Any
    ends: tuple[Any, ...] = ()  # outlines at θ_lo, θ_hi
    com_box: Any = None
    drawn: FootView | None = None


class WalkScene:
    """Handles of one walk's scene and :meth:`update` from frames.

    Args:
        server: A running ``viser.ViserServer``.
        geometry: Fixed sizes.
        full_robot: Draw the robot's meshes (``geometry.robot``; else the robot is its CoM
            point).
    """

    def __init__(self, server: Any, geometry: SceneGeometry, *, full_robot: bool = True):
        self.server = server
        self.geometry = geometry
        scene = server.scene
        scene.add_grid("/ground", width=20.0, height=20.0, cell_size=0.5, position=(4, 0, 0))
        self.urdf: Any = None
        self._qmap: Any = None
        self.robot = scene.add_frame("/robot", show_axes=False, visible=full_robot)
        if full_robot:
            from viser.extras import ViserUrdf

            from steprot.plants.mujoco.robot import load_robot
            from steprot.viewer.robot import QposMap, load_robot_urdf

            robot = load_robot(geometry.robot)
            self.urdf = ViserUrdf(server, load_robot_urdf(robot), root_node_name="/robot")
            self._qmap = QposMap(self.urdf.get_actuated_joint_names(), robot)
        self._full_robot = full_robot
        self.show_pushes = self.show_estimate = True  # the "Layers" checkboxes
        self.layer_controls: dict[str, Any] = {}
        self._last_frame: SceneFrame | None = None
        self._overlay: list[Any] = []  # every node below, removed by reset()
        self._build_overlays()

    def _add(self, handle: Any) -> Any:
        self._overlay.append(handle)
        return handle

    def _build_overlays(self) -> None:
        scene, g = self.server.scene, self.geometry
        self.com = self._add(
            scene.add_icosphere(
                "/com", radius=0.05 if self._full_robot else 0.08, color=COM_RGB, cast_shadow=False
            )
        )
        self.fov = self._add(
            scene.add_line_segments(
                "/fov", circle(g.fov_radius, z=Z_LINE), (60, 160, 255), thickness=0.02
            )
        )
        # Why the latest QP was infeasible and what the robot executes instead: above the
        # robot, hidden while the QPs are feasible.
        self.causes = self._add(
            scene.add_label("/mpc/infeasible", "", visible=False, anchor="bottom-center")
        )
        self.pedestrians: list[Any] = []
        self.steps: list[_FootNodes] = []
        self.executed: list[tuple[Any, FootView | None]] = []
        self.support = self._foot("/plan/support", SUPPORT_RGB, com_box=True)
        self.lines = {
            name: self._add(
                scene.add_line_segments(
                    name, polyline(np.zeros((0, 2)), Z_LINE), rgb, thickness=width, visible=False
                )
            )
            for name, rgb, width in (
                ("/plan/com", COM_RGB, 0.02),
                ("/plan/cop", COP_RGB, 0.02),
                ("/trail", (60, 60, 60), 0.01),
            )
        }
        self._drawn_lines: dict[str, Any] = {}
        self.pushes: list[tuple[Any, Any]] = []  # (arrow, label) of each push shown
        self.estimate: dict[str, Any] = {}  # the /estimate nodes, once a frame has one

    def show_goals(self, robot_goal: np.ndarray | None, pedestrian_goals: np.ndarray) -> None:
        """Crosses on the floor at the walk's goal and at each pedestrian's (static nodes)."""
        scene = self.server.scene
        marks = [] if robot_goal is None else [("/goals/robot", robot_goal, GOAL_RGB, 0.25)]
        marks += [
            (f"/goals/p{i}", g, PEDESTRIAN_GOAL_RGB, 0.12)
            for i, g in enumerate(np.asarray(pedestrian_goals, dtype=float).reshape(-1, 2))
        ]
        for name, (x, y), rgb, half in marks:
            segments = np.array(
                [
                    [[x - half, y - half, Z_LINE], [x + half, y + half, Z_LINE]],
                    [[x - half, y + half, Z_LINE], [x + half, y - half, Z_LINE]],
                ]
            )
            self._add(scene.add_line_segments(name, segments, rgb, thickness=0.02))

    def add_layer_controls(self) -> None:
        """A "Layers" folder in the GUI: show or hide the robot, pushes, estimated CoM."""
        gui = self.server.gui
        with gui.add_folder("Layers"):
            robot = gui.add_checkbox("Robot", True, hint="the robot's meshes")
            pushes = gui.add_checkbox(
                "Pushes",
                True,
                hint=f"magenta arrow at the base, {PUSH_SCALE:g} m per m/s of Δv",
            )
            estimate = gui.add_checkbox(
                "Estimated CoM", True, hint="wireframe: the CoM the controller acted on; red: true"
            )
        robot.on_update(lambda _: setattr(self.robot, "visible", bool(robot.value)))

        def layers(_: Any) -> None:
            self.show_pushes, self.show_estimate = bool(pushes.value), bool(estimate.value)
            if self._last_frame is not None:
                self.update(self._last_frame)

        pushes.on_update(layers)
        estimate.on_update(layers)
        self.layer_controls = {"robot": robot, "pushes": pushes, "estimate": estimate}

    def reset(self, geometry: SceneGeometry) -> None:
        """Forget the drawn run; rebuild the overlays when the sizes change (Δθ, method)."""
        if geometry == self.geometry:
            self.update(SceneFrame(time=0.0, com=np.array([0.0, 0.0, geometry.com_height])))
            return
        for handle in reversed(self._overlay):
            handle.remove()
        self._overlay = []
        self.geometry = geometry
        self._build_overlays()

    @property
    def node_names(self) -> list[str]:
        """Names of every node in the server's scene (sorted)."""
        return sorted(self.server.scene._handle_from_node_name)

    # -- node factories --------------------------------------------------------------------
    def _foot(
        self, name: str, rgb: tuple[int, int, int], *, com_box: bool = False, interval: bool = False
    ) -> _FootNodes:
        scene, g = self.server.scene, self.geometry
        box = self._add(
            scene.add_box(
                name,
                color=rgb,
                dimensions=(*g.foot, 2 * Z_FOOT),
                opacity=0.85,
                cast_shadow=False,
                visible=False,
            )
        )
        reduced = self._add(
            scene.add_line_segments(
                f"{name}/reduced",
                rectangle_outline(*g.reduced_foot, z=Z_LINE),
                SAFE_RGB,
                thickness=0.006,
            )
        )
        ends = (
            tuple(
                self._add(
                    scene.add_line_segments(
                        f"{name}/{end}",
                        rectangle_outline(*g.foot, z=Z_LINE),
                        color,
                        thickness=0.006,
                    )
                )
                for end, color in zip(("lo", "hi"), INTERVAL_RGB, strict=True)
            )
            if interval
            else ()
        )
        box_handle = (
            self._add(
                scene.add_line_segments(
                    f"{name}/com_box",
                    rectangle_outline(*g.com_box, z=Z_LINE),
                    SAFE_RGB,
                    thickness=0.01,
                )
            )
            if com_box
            else None
        )
        return _FootNodes(box, reduced, ends, box_handle)

    def _pedestrian(self, i: int) -> Any:
        scene, g = self.server.scene, self.geometry
        h = g.pedestrian_height
        handle = self._add(
            scene.add_cylinder(
                f"/pedestrians/p{i}",
                radius=g.pedestrian_radius,
                height=h,
                color=PEDESTRIAN_RGB,
                cast_shadow=False,
            )
        )
        self._add(
            scene.add_cylinder(
                f"/pedestrians/p{i}/safety",
                radius=g.safety_distance,
                height=0.004,
                color=DISC_RGB,
                opacity=0.3,
                position=(0.0, 0.0, 0.002 - 0.5 * h),
                cast_shadow=False,
                receive_shadow=False,
            )
        )
        return handle

    # -- updates ---------------------------------------------------------------------------
    def _place(self, nodes: _FootNodes, foot: FootView | None) -> None:
        if foot == nodes.drawn:
            return
        nodes.drawn = foot
        nodes.box.visible = foot is not None
        if foot is None:
            return
        nodes.box.position = (foot.x, foot.y, Z_FOOT)
        nodes.box.wxyz = yaw_quaternion(foot.yaw)
        for node, k in zip(nodes.ends, (0, 1), strict=False):
            node.visible = foot.rotates
            if foot.interval is not None:
                node.wxyz = yaw_quaternion(foot.interval[k] - foot.yaw)
        if nodes.com_box is not None:
            nodes.com_box.position = (*com_box_centre(foot, self.geometry.com_box[1]), 0.0)

    def update(self, frame: SceneFrame) -> None:
        """Draw one frame (call from any thread; viser queues the messages)."""
        server, g = self.server, self.geometry
        self._last_frame = frame
        with server.atomic():
            if frame.robot is not None and self.urdf is not None:
                position, wxyz = self._qmap.base(frame.robot.qpos)
                self.robot.position, self.robot.wxyz = position, wxyz
                self.urdf.update_cfg(self._qmap.configuration(frame.robot.qpos))
            self.com.position = tuple(float(v) for v in frame.com)
            self._show_causes(frame)
            self.fov.position = (float(frame.com[0]), float(frame.com[1]), 0.0)
            k = len(frame.pedestrians)
            while len(self.pedestrians) < k:
                self.pedestrians.append(self._pedestrian(len(self.pedestrians)))
            for i, handle in enumerate(self.pedestrians):
                handle.visible = i < k
                if i < k:
                    x, y = frame.pedestrians[i]
                    handle.position = (float(x), float(y), 0.5 * g.pedestrian_height)
            self._place(self.support, frame.support)
            while len(self.steps) < len(frame.planned):
                self.steps.append(
                    self._foot(f"/plan/step{len(self.steps)}", PLANNED_RGB, interval=True)
                )
            for j, nodes in enumerate(self.steps):
                self._place(nodes, frame.planned[j] if j < len(frame.planned) else None)
            self._update_executed(frame.executed)
            for name, points in (
                ("/plan/com", frame.com_preview),
                ("/plan/cop", frame.cop_preview),
                ("/trail", frame.com_trail),
            ):
                self._update_line(name, points)
            base = frame.com if frame.robot is None else frame.robot.qpos[:3]
            self._update_pushes(frame.pushes if self.show_pushes else (), base)
            self._update_estimate(frame)

    def _update_pushes(self, pushes: tuple[PushView, ...], base: np.ndarray) -> None:
        """One arrow per push shown, ending at the base and :data:`PUSH_SCALE` long per m/s."""
        scene = self.server.scene
        while len(self.pushes) < len(pushes):
            name = f"/pushes/p{len(self.pushes)}"
            arrow = self._add(
                scene.add_arrows(
                    name,
                    np.zeros((1, 2, 3), np.float32),
                    PUSH_RGB,
                    shaft_radius=0.015,
                    head_radius=0.04,
                    head_length=0.08,
                    visible=False,
                )
            )
            label = self._add(scene.add_label(f"{name}/label", "", visible=False))
            self.pushes.append((arrow, label))
        head = np.asarray(base, dtype=float)[:3]
        for j, (arrow, label) in enumerate(self.pushes):
            shown = j < len(pushes)
            if arrow.visible != shown:
                arrow.visible = label.visible = shown
            if not shown:
                continue
            push = pushes[j]
            tail = head - PUSH_SCALE * np.array([*push.dv, 0.0])
            arrow.points = np.array([[tail, head]], np.float32)
            text = f"push {push.speed:.2f} m/s" + ("" if push.acting else " (ended)")
            if label.text != text:
                label.text = text
            label.position = tuple(float(v) for v in tail)

    def _update_estimate(self, frame: SceneFrame) -> None:
        """The CoM the controller acted on, around the true CoM, with both ground rings.

        The estimate is a wireframe sphere larger than the true CoM's (they are millimetres
        apart: an offset shows as the red sphere off its centre); a label gives the offset.
        """
        if frame.com_estimated is None and not self.estimate:
            return  # nothing to draw: the nodes are made at the first estimate
        if not self.estimate:
            scene = self.server.scene
            ring = circle(ESTIMATE_RADIUS, z=Z_LINE, segments=36)
            self.estimate = {
                "group": self._add(scene.add_frame("/estimate", show_axes=False)),
                "com": self._add(
                    scene.add_icosphere(
                        "/estimate/com",
                        radius=ESTIMATE_RADIUS,
                        color=ESTIMATE_RGB,
                        subdivisions=2,
                        wireframe=True,
                        cast_shadow=False,
                    )
                ),
                "ground": self._add(
                    scene.add_line_segments("/estimate/ground", ring, ESTIMATE_RGB, thickness=0.01)
                ),
                "true_ground": self._add(
                    scene.add_line_segments("/estimate/true_ground", ring, COM_RGB, thickness=0.01)
                ),
                "label": self._add(scene.add_label("/estimate/label", "")),
            }
        nodes = self.estimate
        shown = self.show_estimate and frame.com_estimated is not None
        if nodes["group"].visible != shown:
            nodes["group"].visible = shown
        if not shown or frame.com_estimated is None:
            return
        x, y = (float(v) for v in frame.com_estimated[:2])
        c = frame.com
        nodes["com"].position = (x, y, float(c[2]))
        nodes["ground"].position = (x, y, 0.0)
        nodes["true_ground"].position = (float(c[0]), float(c[1]), 0.0)
        off = math.hypot(x - float(c[0]), y - float(c[1]))
        nodes["label"].text = f"CoM estimate {1e3 * off:.1f} mm off"
        nodes["label"].position = (x, y - 2.0 * ESTIMATE_RADIUS, 0.0)

    def _show_causes(self, frame: SceneFrame) -> None:
        """The label above the robot: why the latest QP was infeasible, and what instead."""
        by = f" by {1e3 * frame.infeasible_by:.1f} mm" if frame.infeasible_by > 0 else ""
        text = (
            f"QP infeasible{by}: "
            + ", ".join(frame.infeasible_causes)
            + (f" → {frame.fallback}" if frame.fallback else "")
            if frame.infeasible_causes
            else ""
        )
        if text != self.causes.text:
            self.causes.text = text
        self.causes.visible = bool(text)
        if text:
            self.causes.position = (float(frame.com[0]), float(frame.com[1]), 2.0)

    def _update_line(self, name: str, points: np.ndarray | None) -> None:
        if self._drawn_lines.get(name) is points:  # previews change at the MPC rate only
            return
        self._drawn_lines[name] = points
        handle = self.lines[name]
        handle.visible = points is not None and len(points) > 1
        if handle.visible:
            z = 0.005 if name == "/trail" else Z_LINE + 0.003
            handle.points = polyline(np.asarray(points), z)

    def _update_executed(self, executed: tuple[FootView, ...]) -> None:
        scene, g = self.server.scene, self.geometry
        while len(self.executed) < len(executed):
            handle = self._add(
                scene.add_box(
                    f"/executed/s{len(self.executed)}",
                    color=EXECUTED_RGB,
                    dimensions=(*g.foot, Z_FOOT),
                    cast_shadow=False,
                    visible=False,
                )
            )
            self.executed.append((handle, None))
        for k, (handle, drawn) in enumerate(self.executed):
            foot = executed[k] if k < len(executed) else None
            if foot == drawn:
                continue
            handle.visible = foot is not None
            if foot is not None:
                handle.position = (foot.x, foot.y, 0.5 * Z_FOOT)
                handle.wxyz = yaw_quaternion(foot.yaw)
            self.executed[k] = (handle, foot)
