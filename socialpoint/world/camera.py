"""Robot cameras: pose, OpenGL view/projection matrices, analytic projection.

Matrices follow pybullet's conventions (``computeViewMatrix`` /
``computeProjectionMatrixFOV``, OpenGL, column vectors) and are built here with
numpy so projection needs no simulator; a test holds them equal to pybullet's.
Pixel coordinates: u to the right, v down, origin at the top-left image corner,
pixel centres at half-integers (``u = 0.5`` is the centre of column 0).
"""

from __future__ import annotations

import math

import numpy as np

from socialpoint.world.config import CameraConfig


def look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray) -> np.ndarray:
    """OpenGL view matrix (4x4) looking from ``eye`` to ``target`` (world, m)."""
    f = target - eye
    f = f / np.linalg.norm(f)
    s = np.cross(f, up)
    s = s / np.linalg.norm(s)
    u = np.cross(s, f)
    m = np.eye(4)
    m[0, :3] = s
    m[1, :3] = u
    m[2, :3] = -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def perspective(fov_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    """OpenGL perspective projection (4x4) with vertical field of view ``fov_deg``."""
    t = 1.0 / math.tan(math.radians(fov_deg) / 2.0)
    m = np.zeros((4, 4))
    m[0, 0] = t / aspect
    m[1, 1] = t
    m[2, 2] = (near + far) / (near - far)
    m[2, 3] = 2.0 * near * far / (near - far)
    m[3, 2] = -1.0
    return m


class Camera:
    """A pinhole camera fixed above and behind an arm base, looking over the table.

    Args:
        cfg: Camera intrinsics and mounting.
        base_xy: World position of the arm base (m).
        base_yaw: Heading of the arm (rad); the camera looks along it.
    """

    def __init__(self, *, cfg: CameraConfig, base_xy: tuple[float, float], base_yaw: float
                 ) -> None:
        self.cfg = cfg
        heading = np.array([math.cos(base_yaw), math.sin(base_yaw), 0.0])
        self.eye = (np.array([base_xy[0], base_xy[1], cfg.height_above_table])
                    - cfg.behind_base * heading)
        pitch = math.radians(cfg.pitch_deg)
        forward = math.cos(pitch) * heading + np.array([0.0, 0.0, -math.sin(pitch)])
        self.forward = forward
        self.target = self.eye + forward
        self.up = np.array([0.0, 0.0, 1.0])
        self.view = look_at(self.eye, self.target, self.up)
        self.projection = perspective(cfg.vertical_fov_deg, cfg.width / cfg.height,
                                      cfg.near, cfg.far)
        self._pv = self.projection @ self.view

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) in pixels."""
        return self.cfg.width, self.cfg.height

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Project world points to pixels.

        Args:
            points: World points (m), shape (n, 3) (or one point, shape (3,)).

        Returns:
            (uv, visible): uv of shape (n, 2) in pixels; visible is a bool array,
            True where the point is in front of the camera, between the clipping
            planes and inside the image.
        """
        pts = np.asarray(points, dtype=np.float64)
        if pts.shape[-1:] != (3,) or pts.ndim > 2:
            raise ValueError(f"project takes world points of shape (n, 3) (or one of shape "
                             f"(3,)), got shape {pts.shape}")
        pts = pts.reshape(-1, 3)
        h = np.c_[pts, np.ones(len(pts))] @ self._pv.T
        w = h[:, 3]
        with np.errstate(divide="ignore", invalid="ignore"):
            ndc = h[:, :3] / w[:, None]
        width, height = self.cfg.width, self.cfg.height
        uv = np.c_[(ndc[:, 0] + 1.0) * 0.5 * width, (1.0 - ndc[:, 1]) * 0.5 * height]
        visible = ((w > 0) & (np.abs(ndc[:, 2]) <= 1.0) & (uv[:, 0] >= 0) & (uv[:, 0] < width)
                   & (uv[:, 1] >= 0) & (uv[:, 1] < height))
        return uv, visible

    def holds_whole(self, points: np.ndarray) -> bool:
        """Whether every one of ``points`` (world, m; the corners of a body) projects inside
        the image's samples — no pixel of the image's edge covered, so that a rendered blob
        of the body is not cut by the frame (TinyRenderer samples column i at u = i and row
        j at v = j + 1)."""
        uv, visible = self.project(points)
        width, height = self.cfg.width, self.cfg.height
        return bool(np.all(visible & (uv[:, 0] > 0) & (uv[:, 0] < width - 1)
                           & (uv[:, 1] > 1) & (uv[:, 1] < height)))

    def ray_angle_deg(self, a: np.ndarray, b: np.ndarray) -> float:
        """Angle (degrees) between the rays from the camera eye to world points a and b."""
        da, db = a - self.eye, b - self.eye
        cos = float(da @ db / (np.linalg.norm(da) * np.linalg.norm(db)))
        return math.degrees(math.acos(max(-1.0, min(1.0, cos))))
