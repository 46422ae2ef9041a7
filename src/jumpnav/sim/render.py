"""Offscreen rendering of a MuJoCo scene to RGB frames (EGL, headless), for GIF videos.

``mujoco.Renderer`` chooses its OpenGL backend from ``MUJOCO_GL`` when mujoco is first
imported, which the CLI cannot control; this renderer makes its own EGL context instead.
"""

from __future__ import annotations

import mujoco
import numpy as np

from jumpnav.errors import ModelError


class OffscreenRenderer:
    """Renders frames of (model, data) from a camera tracking a body."""

    def __init__(self, model: mujoco.MjModel, width: int = 480, height: int = 320, track_body: str = "trunk",
                 distance_m: float = 1.4, elevation_deg: float = -20.0, azimuth_deg: float = 135.0):
        try:
            from mujoco.egl import GLContext
            self._gl = GLContext(width, height)
            self._gl.make_current()
        except Exception as e:  # no EGL on this machine
            raise ModelError(f"no offscreen OpenGL (EGL) renderer available: {e}") from None
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, height)
        self.model = model
        self.width, self.height = width, height
        self._ctx = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._ctx)
        self._scene = mujoco.MjvScene(model, maxgeom=2000)
        self._opt = mujoco.MjvOption()
        self._cam = mujoco.MjvCamera()
        self._cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        self._cam.trackbodyid = model.body(track_body).id
        self._cam.distance, self._cam.elevation, self._cam.azimuth = distance_m, elevation_deg, azimuth_deg
        self._rect = mujoco.MjrRect(0, 0, width, height)
        self._rgb = np.zeros((height, width, 3), dtype=np.uint8)

    def render(self, data: mujoco.MjData) -> np.ndarray:
        """One RGB frame (height, width, 3) uint8."""
        mujoco.mjv_updateScene(self.model, data, self._opt, None, self._cam, mujoco.mjtCatBit.mjCAT_ALL, self._scene)
        mujoco.mjr_render(self._rect, self._scene, self._ctx)
        mujoco.mjr_readPixels(self._rgb, None, self._rect, self._ctx)
        return np.flipud(self._rgb).copy()

    def close(self) -> None:
        self._ctx.free()
        self._gl.free()


def renderer_available() -> str | None:
    """None if an offscreen EGL context can be made here, else the reason it cannot."""
    try:
        from mujoco.egl import GLContext
        ctx = GLContext(16, 16)
        ctx.make_current()
        ctx.free()
    except Exception as e:
        return str(e) or type(e).__name__
    return None
