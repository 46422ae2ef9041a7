"""The robot's collision geometry in the sagittal plane, shared by the NLP and the checks.

The trunk is a box (``body.size_m``: length x height), the payload a box on top of it
(``payload_center_m()``, ``payload.size_m``), the legs segments hip-knee-foot with a thickness,
and the feet balls of ``foot_radius_m``. Points are given in the body frame (x forward, z up,
origin at the trunk centre, which is on the hip line).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from jumpnav.robot.params import RobotParams


@dataclass(frozen=True)
class BodyOutline:
    """Corners [m] of the trunk box and of the payload box in the body frame, (x, z) rows."""

    body_corners: np.ndarray
    payload_corners: np.ndarray  # empty (0, 2) without payload

    @classmethod
    def from_params(cls, params: RobotParams) -> "BodyOutline":
        lx, _ly, lz = params.body.size_m
        body = np.array([[lx / 2, -lz / 2], [lx / 2, lz / 2], [-lx / 2, lz / 2], [-lx / 2, -lz / 2]])
        if params.payload.present:
            px, _py, pz = params.payload_center_m()
            sx, _sy, sz = params.payload.size_m
            pay = np.array([[px + sx / 2, pz - sz / 2], [px + sx / 2, pz + sz / 2],
                            [px - sx / 2, pz + sz / 2], [px - sx / 2, pz - sz / 2]])
        else:
            pay = np.zeros((0, 2))
        return cls(body, pay)

    def hull_points(self) -> np.ndarray:
        """Body-frame points whose convex hull contains trunk and payload (extra key points of
        the bounding box besides the paper's six): the trunk's bottom corners and the top
        corners of the payload (or of the trunk when there is none), plus the trunk's top
        corners when the payload is narrower than the trunk."""
        pts = [self.body_corners[0], self.body_corners[3]]
        if len(self.payload_corners):
            pts += [self.payload_corners[1], self.payload_corners[2]]
            pts += [self.body_corners[1], self.body_corners[2]]
        else:
            pts += [self.body_corners[1], self.body_corners[2]]
        return np.array(pts)

    @property
    def top_m(self) -> float:
        """Highest body-frame z of trunk or payload [m]."""
        z = [self.body_corners[:, 1].max()]
        if len(self.payload_corners):
            z.append(self.payload_corners[:, 1].max())
        return float(max(z))


def rot(theta: float) -> np.ndarray:
    """Body-to-world rotation of (x, z) for a pitch (nose down positive), numpy."""
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, s], [-s, c]])
