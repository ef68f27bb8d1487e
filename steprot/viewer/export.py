"""A standalone HTML playback page of a saved run (``steprot view RUN.npz --html OUT.html``).

viser's scene serializer records the scene messages with sleeps between frames; its
``as_html()`` embeds them in viser's single-file client, which plays them back from
``file://`` with no server (GUI controls are not recorded: the page has viser's own
playback bar).
"""

from __future__ import annotations

import logging
from pathlib import Path

from steprot.viewer.recording import Recording, frame_times
from steprot.viewer.scene import WalkScene
from steprot.viewer.server import ViewerSettings, start_server, stop_server

logger = logging.getLogger(__name__)


def export_html(
    recording: Recording, path: str | Path, *, settings: ViewerSettings | None = None
) -> Path:
    """Write a standalone playback page of a run.

    Args:
        recording: The run.
        path: Output ``.html`` file.
        settings: ``replay_fps`` sets the recorded frame rate [Hz]; environment map and
            shadows are recorded as set. A temporary server on a free port is used.

    Returns:
        The written path. Size: ~6 MB of Talos meshes (base64) plus ~2 kB per frame.
    """
    settings = settings or ViewerSettings()
    server = start_server(
        ViewerSettings(
            host="127.0.0.1",
            port=0,
            environment_map=settings.environment_map,
            shadows=settings.shadows,
            replay_fps=settings.replay_fps,
        )
    )
    try:
        serializer = server.get_scene_serializer()
        scene = WalkScene(server, recording.geometry, full_robot=recording.full_robot)
        scene.show_goals(recording.robot_goal, recording.pedestrian_goals)
        times = frame_times(recording, settings.replay_fps)
        for t in times:
            scene.update(recording.frame_at(float(t)))
            serializer.insert_sleep(1.0 / settings.replay_fps)
        html = serializer.as_html()
    finally:
        stop_server(server)
    path = Path(path)
    path.write_text(html, encoding="utf-8")
    logger.info("wrote %s: %d frames, %.1f MB", path, len(times), len(html) / 1e6)
    return path
