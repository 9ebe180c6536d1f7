"""The on-board camera: pinhole with radial distortion, fixed to the capsule,
looking up at the canopy markers (alex-reference section 4, FORMAT.md).

Projection of a point p in capsule axes (from the capsule CG)::

    X_cam = Rᵀ (p − c)          R = Rz(yaw) Ry(pitch) Rx(roll), c = camera centre
    x = X/Z, y = Y/Z, r² = x² + y²
    x_d = x (1 + k1 r² + k2 r⁴)  (same for y)
    u = fx x_d + cx, v = fy y_d + cy

The canopy pose comes from the four coplanar markers by PnP; the
relative-motion channels from that pose are ``relative_motion``. The equations
are written out in docs/video.md for the C++ sensor model.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

import numpy as np

from .. import _core
from .._core import ModelError
from ..config import settings


def trim_offset() -> tuple[float, float]:
    """(x, y) [m] of p_rel at nominal trim, which xm and ym are counted from (data/video.toml)."""
    trim = settings("video")["relative_motion"]
    return trim["trim_x_m"], trim["trim_y_m"]


def rotation_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


class CanopyFix(NamedTuple):
    """The canopy pose from one frame's markers, in capsule axes."""
    R_rel: np.ndarray          # canopy axes -> capsule axes (includes the rigging pitch)
    p_rel: np.ndarray          # canopy CG from the capsule CG, capsule axes (m)
    reprojection_px: float     # RMS residual over the marker coordinates


@dataclass(frozen=True, eq=False)
class Camera:
    """Intrinsics, radial distortion and mount of the capsule camera (immutable)."""
    fx: float
    fy: float
    cx: float
    cy: float
    k1: float
    k2: float
    width: int
    height: int
    R_mount: np.ndarray        # columns: camera axes in capsule axes
    c_mount: np.ndarray        # camera centre from the capsule CG, capsule axes (m)

    @classmethod
    def from_record_meta(cls, meta: dict) -> "Camera":
        """The camera of a flight record's JSON (the ``camera`` object)."""
        cam = meta.get("camera")
        if not isinstance(cam, dict):
            raise ModelError("record JSON: no 'camera' object")
        if cam.get("model", "pinhole-radial") != "pinhole-radial":
            raise ModelError(f"record JSON: camera.model '{cam['model']}' is not supported (pinhole-radial)")
        try:
            rpy = [float(a) for a in cam["rpy_capsule_rad"]]
            pos = np.array(cam["position_capsule_m"], dtype=float)
            vals = {k: float(cam[k]) for k in ("fx", "fy", "cx", "cy")}
            size = int(cam["width"]), int(cam["height"])
        except KeyError as e:
            raise ModelError(f"record JSON: camera.{e.args[0]} is missing") from None
        if len(rpy) != 3 or pos.shape != (3,):
            raise ModelError("record JSON: camera.rpy_capsule_rad and camera.position_capsule_m need 3 values")
        R = rotation_rpy(*rpy)
        R.flags.writeable = False
        pos.flags.writeable = False
        return cls(**vals, k1=float(cam.get("k1", 0.0)), k2=float(cam.get("k2", 0.0)),
                   width=size[0], height=size[1], R_mount=R, c_mount=pos)

    @property
    def K(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def dist_coeffs(self) -> np.ndarray:
        """OpenCV's (k1, k2, p1, p2): the same radial model, no tangential terms."""
        return np.array([self.k1, self.k2, 0.0, 0.0])

    @cached_property
    def core(self) -> _core.CameraModel:
        """The C++ camera (cpp/src/camera_model.cpp), the one projection of alexcore."""
        c = _core.CameraModel()
        for k in ("width", "height", "fx", "fy", "cx", "cy", "k1", "k2"):
            setattr(c, k, getattr(self, k))
        c.position = np.asarray(self.c_mount, float)
        c.R = np.asarray(self.R_mount, float)
        return c

    def undistort(self, xy_d: np.ndarray, iterations: int = 20) -> np.ndarray:
        """Inverse of ``distort``: Newton on the radius, r_d = r (1 + k1 r² + k2 r⁴)."""
        xy_d = np.asarray(xy_d, dtype=float)
        if self.k1 == 0.0 and self.k2 == 0.0:
            return xy_d
        rd = np.sqrt(np.sum(xy_d * xy_d, axis=-1, keepdims=True))
        r = rd.copy()
        for _ in range(iterations):
            f = r * (1.0 + self.k1 * r**2 + self.k2 * r**4) - rd
            r = r - f / (1.0 + 3.0 * self.k1 * r**2 + 5.0 * self.k2 * r**4)
            if np.all(np.abs(f) < 1e-15):
                break
        scale = np.divide(r, rd, out=np.ones_like(rd), where=rd > 0)
        return xy_d * scale

    def project(self, points_capsule: np.ndarray) -> np.ndarray:
        """Pixels (..., 2) of points (..., 3) in capsule axes; NaN behind the camera (C++)."""
        P = np.asarray(points_capsule, dtype=float)
        return _core.camera_project(self.core, P.reshape(-1, 3)).reshape(P.shape[:-1] + (2,))

    def normalised(self, uv: np.ndarray) -> np.ndarray:
        """Undistorted normalised coordinates (x, y) of pixels (..., 2): the viewing rays (x, y, 1)."""
        uv = np.asarray(uv, dtype=float)
        return self.undistort(np.stack([(uv[..., 0] - self.cx) / self.fx, (uv[..., 1] - self.cy) / self.fy], axis=-1))

    def canopy_pose_from_pixels(self, uv: np.ndarray, markers_canopy: np.ndarray) -> CanopyFix | None:
        """Canopy pose from the four markers' pixels (4, 2) by PnP; None if it has no solution.

        IPPE gives the two poses a planar target allows; they are refined by
        Levenberg–Marquardt on the pixel residual (the maximum-likelihood pose
        under pixel noise) and the one with the smaller residual is kept.
        """
        import cv2   # here, not at the top: simulating a flight needs the camera model but not OpenCV
        uv = np.ascontiguousarray(uv, dtype=float).reshape(-1, 1, 2)
        obj = np.ascontiguousarray(markers_canopy, dtype=float).reshape(-1, 1, 3)
        if not np.all(np.isfinite(uv)):
            return None
        K, dist = self.K, self.dist_coeffs
        try:
            n, rvecs, tvecs, _ = cv2.solvePnPGeneric(obj, uv, K, dist, flags=cv2.SOLVEPNP_IPPE)
        except cv2.error:
            return None

        def residual(rvec, tvec):
            proj = cv2.projectPoints(obj, rvec, tvec, K, dist)[0]
            return float(np.sqrt(np.mean(np.sum((proj - uv) ** 2, axis=-1))))
        # Refine the better IPPE pose; the other one too if it starts below where the first ends.
        candidates = sorted((residual(r, t), r, t) for r, t in zip(rvecs[:n], tvecs[:n]) if t[2, 0] > 0)
        best = None
        for rms0, rvec, tvec in candidates:
            if best is not None and rms0 >= best[0]:
                break
            rvec, tvec = cv2.solvePnPRefineLM(obj, uv, K, dist, rvec, tvec)
            rms = residual(rvec, tvec)
            if tvec[2, 0] > 0 and (best is None or rms < best[0]):
                best = (rms, rvec, tvec)
        if best is None:
            return None
        rms, rvec, tvec = best
        R_pnp = cv2.Rodrigues(rvec)[0]                   # canopy axes -> camera axes
        return CanopyFix(R_rel=self.R_mount @ R_pnp, p_rel=self.c_mount + self.R_mount @ tvec[:, 0],
                         reprojection_px=rms)

    def pair_yaws(self, uv: np.ndarray, markers_canopy: np.ndarray, fix: CanopyFix,
                  pairs=((0, 1), (2, 3))) -> np.ndarray:
        """psi_rel as each marker pair implies it on its own (rad), one per pair.

        The pair's two rays are cut with the markers' plane of the PnP pose;
        the segment between the two points, in canopy axes, is turned against
        the pair's layout by an angle delta about the plane's normal, and
        R_rel Rot(normal, delta) is the pose this pair implies; its yaw is the
        pair's psi_rel. With the right camera model both pairs give the PnP
        psi_rel; their difference is a consistency check of the model.
        """
        import cv2
        m = np.asarray(markers_canopy, dtype=float)
        n_c = _cross(m[1] - m[0], m[2] - m[0])
        n_c = n_c / np.sqrt(n_c @ n_c)                              # plane normal, canopy axes
        n = fix.R_rel @ n_c                                         # ... in capsule axes
        offset = n_c @ m[0] + n @ fix.p_rel                         # plane: n · p = offset
        xy = self.normalised(uv)
        rays = np.concatenate([xy, np.ones(xy.shape[:-1] + (1,))], axis=-1) @ self.R_mount.T
        s = (offset - n @ self.c_mount) / (rays @ n)
        points = fix.R_rel.T @ (self.c_mount + s[:, None] * rays - fix.p_rel).T   # canopy axes, columns
        yaws = []
        for a, b in pairs:
            # The pair's segment turns the canopy about the plane normal by delta.
            d, e = points[:, b] - points[:, a], m[b] - m[a]
            delta = np.arctan2(n_c @ _cross(e, d), e @ d)
            R = fix.R_rel @ cv2.Rodrigues(n_c * delta)[0]
            yaws.append(np.arctan2(R[1, 0], R[0, 0]))
        return np.array(yaws)


def _cross(a, b):
    """a × b of two 3-vectors (np.cross costs ten times more on these)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def relative_motion(R_rel: np.ndarray, p_rel: np.ndarray):
    """(xm, ym, psi_rel) of the canopy pose(s) (..., 3, 3), (..., 3) in capsule axes."""
    R_rel, p_rel = np.asarray(R_rel, dtype=float), np.asarray(p_rel, dtype=float)
    x0, y0 = trim_offset()
    return (p_rel[..., 0] - x0, p_rel[..., 1] - y0,
            np.arctan2(R_rel[..., 1, 0], R_rel[..., 0, 0]))


def pixels_from_relative_pose(camera: Camera, markers_canopy: np.ndarray, R_rel: np.ndarray,
                              p_rel: np.ndarray) -> np.ndarray:
    """The markers' pixels (..., 4, 2) for canopy pose(s) R_rel (..., 3, 3), p_rel (..., 3)."""
    m = np.asarray(markers_canopy, dtype=float)
    points = np.asarray(p_rel, dtype=float)[..., None, :] + m @ np.swapaxes(np.asarray(R_rel, dtype=float), -1, -2)
    return camera.project(points)


def markers_from_record_meta(meta: dict) -> np.ndarray:
    """The marker layout (4, 3) in canopy axes from the canopy CG (``markers_canopy_m``)."""
    m = np.array(meta.get("markers_canopy_m", []), dtype=float)
    if m.shape != (4, 3):
        raise ModelError(f"record JSON: markers_canopy_m must be 4 points of 3 coordinates, got shape {m.shape}")
    return m
