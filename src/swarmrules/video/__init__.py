"""Video in and out (SPEC §6): render trajectories to video, track videos to trajectories.

- ``render_video(traj, path, RenderOptions())``: a top-down video of a trajectory, with a
  calibration sidecar (``<video>.json``) so that tracking it recovers metres.
- ``track_video(path, TrackOptions())``: background, blob detection, splitting of touching
  agents, linking into identities, gap bridging and pixel-to-metre calibration; returns a
  ``TrackResult`` holding the ``Trajectory`` and a summary.
- ``synthetic_footage.make_footage(path)``: a realistic test video (elongated dark
  animals, off-centre arena, a bright obstacle, compression, touching pairs) with its
  ground truth.
"""

import os

# FFmpeg and OpenCV print their own diagnostics straight to the process's stderr (for a
# damaged file, one line per broken packet), which would break the one-`error:`-line
# contract of the CLI. Silence them unless the user asked for them; this must happen
# before OpenCV initialises its FFmpeg backend.
os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")
os.environ.setdefault("OPENCV_LOG_LEVEL", "SILENT")

from swarmrules.video.calibration import Calibration  # noqa: E402
from swarmrules.video.render import RenderOptions, render_video  # noqa: E402
from swarmrules.video.track import TrackOptions, TrackResult, track_video  # noqa: E402

__all__ = [
    "Calibration",
    "RenderOptions",
    "TrackOptions",
    "TrackResult",
    "render_video",
    "track_video",
]
