"""Simulated sensors: a D435-like depth camera (ray casting) and a T265-like tracking camera."""

from jumpnav.perception.depth_camera import DepthCamera, DepthCameraParams, DepthFrame
from jumpnav.perception.tracking_camera import PoseEstimate, TrackingCamera, TrackingCameraParams

__all__ = ["DepthCamera", "DepthCameraParams", "DepthFrame", "PoseEstimate", "TrackingCamera",
           "TrackingCameraParams"]
