"""Video of a simulated jump with MuJoCo's offscreen renderer.

The simulation keeps the robot's ``qpos`` at the video's frame rate (:class:`VideoRecorder`);
:meth:`VideoRecorder.save` renders them in a child process, ``python -m
jumpnav.sim.jump_video``, because MuJoCo picks its OpenGL back end when it is first imported
and a headless machine needs ``MUJOCO_GL=egl`` (GPU or Mesa's EGL) or ``MUJOCO_GL=osmesa``
(software). The child is tried with each; when none works, :class:`VideoUnavailable` says so
plainly. MP4 needs the ``imageio-ffmpeg`` package; a ``.gif`` file name writes a GIF with
Pillow instead.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from jumpnav.errors import JumpnavError


class VideoUnavailable(JumpnavError):
    """No offscreen OpenGL back end (or no video writer) is available on this machine."""


class VideoRecorder:
    """Keeps ``qpos`` snapshots at ``fps`` frames per simulated second (slow motion when
    ``slowdown`` > 1: more frames per simulated second, played at ``fps``)."""

    def __init__(self, fps: float = 30.0, slowdown: float = 1.0, width: int = 640, height: int = 400):
        self.play_fps = float(fps)
        self.fps = float(fps) * float(slowdown)
        self.width, self.height = int(width), int(height)
        self.frames: list[np.ndarray] = []

    def capture(self, model, data) -> None:
        self.frames.append(np.array(data.qpos))

    def save(self, path: str | Path, scene_xml: str) -> tuple[Path, str]:
        """Render the frames of the scene ``scene_xml`` into ``path`` (.mp4 or .gif).

        Returns (path, the MUJOCO_GL back end used)."""
        path = Path(path)
        if not self.frames:
            raise VideoUnavailable("no frames were captured")
        if path.suffix.lower() not in (".mp4", ".gif"):
            raise VideoUnavailable(f"video file must end in .mp4 or .gif, got {path.name!r}")
        if path.suffix.lower() == ".mp4":
            try:
                import imageio_ffmpeg  # noqa: F401
            except ImportError:
                raise VideoUnavailable("writing MP4 needs the imageio-ffmpeg package "
                                       "(pip install imageio-ffmpeg), or give a .gif file name") from None
        errors = []
        with tempfile.TemporaryDirectory() as tmp:
            job = Path(tmp) / "frames.npz"
            np.savez(job, qpos=np.array(self.frames), xml=np.array(scene_xml), fps=self.play_fps,
                     size=np.array([self.width, self.height]))
            wanted = os.environ.get("MUJOCO_GL")
            for gl in ([wanted] if wanted else []) + [g for g in ("egl", "osmesa") if g != wanted]:
                env = dict(os.environ, MUJOCO_GL=gl, PYOPENGL_PLATFORM=gl)
                run = subprocess.run([sys.executable, "-m", "jumpnav.sim.jump_video", str(job), str(path)],
                                     env=env, capture_output=True, text=True, timeout=1800)
                if run.returncode == 0 and path.is_file():
                    return path, gl
                errors.append(f"MUJOCO_GL={gl}: {run.stderr.strip().splitlines()[-1] if run.stderr.strip() else 'failed'}")
        raise VideoUnavailable("no offscreen renderer works here (" + "; ".join(errors) + "); "
                               "install EGL or OSMesa to render videos")


def _render(job: Path, out: Path) -> None:
    import mujoco

    z = np.load(job)
    model = mujoco.MjModel.from_xml_string(str(z["xml"]))
    data = mujoco.MjData(model)
    w, h = (int(v) for v in z["size"])
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, w)
    model.vis.global_.offheight = max(model.vis.global_.offheight, h)
    renderer = mujoco.Renderer(model, h, w)
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.azimuth, cam.elevation, cam.distance = 90.0, -10.0, 2.0
    frames = []
    for qpos in z["qpos"]:
        data.qpos[:] = qpos
        mujoco.mj_forward(model, data)
        cam.lookat[:] = (qpos[0], 0.0, 0.25)
        renderer.update_scene(data, cam)
        frames.append(renderer.render().copy())
    renderer.close()
    fps = float(z["fps"])
    if out.suffix.lower() == ".gif":
        from PIL import Image

        imgs = [Image.fromarray(f) for f in frames]
        imgs[0].save(out, save_all=True, append_images=imgs[1:], duration=int(round(1000 / fps)), loop=0)
    else:
        import imageio.v2 as imageio

        with imageio.get_writer(out, fps=fps, codec="libx264", quality=7, macro_block_size=8) as wr:
            for f in frames:
                wr.append_data(f)


if __name__ == "__main__":
    _render(Path(sys.argv[1]), Path(sys.argv[2]))
