"""Offscreen MP4 (and PNG snapshot) of a walk: ``mujoco.Renderer`` + imageio-ffmpeg.

``MUJOCO_GL`` must name an offscreen backend before mujoco is imported (``egl`` works on a
CPU-only machine); :mod:`steprot.apps.walk` sets ``egl`` unless it is already set.
"""

from __future__ import annotations

import logging
from pathlib import Path

import mujoco
import numpy as np

from steprot.errors import SteprotError
from steprot.loop import Observer
from steprot.plants.mujoco.robot import floating_base
from steprot.plants.wholebody.plant import Frame

logger = logging.getLogger(__name__)


class VideoRecorder(Observer):
    """Renders frames at a fixed rate from a camera tracking the robot's base.

    Args:
        model: World model.
        path: Output ``.mp4`` (written by :meth:`close`).
        fps: Frames per second of walk time.
        width: Frame width [px].
        height: Frame height [px].

    Raises:
        SteprotError: No offscreen OpenGL context, or imageio/imageio-ffmpeg missing
            (``pip install 'steprot[video]'``).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        path: str | Path,
        *,
        fps: float = 30.0,
        width: int = 640,
        height: int = 480,
    ):
        try:
            import imageio.v2 as imageio
        except ImportError as e:
            raise SteprotError(
                "--video needs imageio and imageio-ffmpeg: pip install 'steprot[video]'"
            ) from e
        try:
            self.renderer = mujoco.Renderer(model, height=height, width=width)
        except Exception as e:  # mujoco raises several types when there is no GL context
            raise SteprotError(
                f"cannot render offscreen ({e}); set MUJOCO_GL=egl or osmesa before starting"
            ) from e
        self.path = Path(path)
        self.writer = imageio.get_writer(self.path, fps=fps, macro_block_size=8)
        self.period = 1.0 / fps
        self.next_time = 0.0
        self.frames = 0
        # A free camera re-aimed at the base every frame (the tracking camera's look-at
        # point started at the world origin, below the robot's base).
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.base = floating_base(model)
        self.camera.distance, self.camera.elevation, self.camera.azimuth = 4.5, -20.0, 135.0
        self.last: np.ndarray | None = None

    def on_frame(self, frame: object) -> None:
        """Render the IK step's frame when a video frame is due."""
        if not isinstance(frame, Frame):
            return
        data, time_s = frame.data, frame.time
        if time_s + 1e-9 < self.next_time:
            return
        self.next_time += self.period
        self.camera.lookat[:2] = data.xpos[self.base, :2]
        self.camera.lookat[2] = 0.7
        self.renderer.update_scene(data, self.camera)
        self.last = self.renderer.render()
        self.writer.append_data(self.last)
        self.frames += 1

    def snapshot(self, path: str | Path) -> None:
        """Save the latest frame as a PNG."""
        if self.last is not None:
            import imageio.v2 as imageio

            imageio.imwrite(Path(path), self.last)

    def close(self) -> None:
        """Finish the MP4 and free the renderer."""
        self.writer.close()
        self.renderer.close()
        logger.info("wrote %s (%d frames)", self.path, self.frames)
