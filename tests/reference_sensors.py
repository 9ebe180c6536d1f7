"""The sensor model in Python, for the tests and the benchmark: the same
definitions as cpp/src/sensors.cpp (docs/sensors.md), written independently on
alexcore's kinematics bindings, numpy and OpenCV: its projection (projectPoints) and the PnP
of alexcore.reconstruction.camera (IPPE + Levenberg-Marquardt, when the true camera is not the
calibrated one; else the true relative pose, as the definition says)."""
import cv2
import numpy as np

import alexcore as ac
from alexcore.reconstruction.camera import Camera


def euler_321(R):
    return np.array([np.arctan2(R[2, 1], R[2, 2]), -np.arcsin(np.clip(R[2, 0], -1, 1)), np.arctan2(R[1, 0], R[0, 0])])


def python_camera(cam: ac.CameraModel) -> Camera:
    return Camera(fx=cam.fx, fy=cam.fy, cx=cam.cx, cy=cam.cy, k1=cam.k1, k2=cam.k2, width=cam.width,
                  height=cam.height, R_mount=np.array(cam.R), c_mount=np.array(cam.position))


def opencv_pixels(cam: Camera, points) -> np.ndarray:
    """Pixels (N, 2) of points (N, 3) in capsule axes by OpenCV's projection; NaN behind the camera."""
    X = (np.asarray(points, float) - cam.c_mount) @ cam.R_mount
    uv = cv2.projectPoints(X, np.zeros(3), np.zeros(3), cam.K, cam.dist_coeffs)[0].reshape(-1, 2)
    uv[X[:, 2] <= 0] = np.nan
    return uv


def measure_trajectory(model, cfg, Q, V, A):
    data = model.create_data()
    cal, true = python_camera(cfg.camera), python_camera(cfg.camera_true)
    markers = np.array(cfg.markers)
    com = model.body(cfg.capsule)["com"]
    out = np.full((len(Q), 26), np.nan)
    for k, (q, v, a) in enumerate(zip(Q, V, A)):
        ac.forward_kinematics(model, data, q, v, a)
        R_cap, t_cap = data.oMi[cfg.capsule]
        omega = data.v[cfg.capsule][3:]
        p_cap = ac.point_position(data, cfg.capsule, com)
        acc = ac.point_acceleration(data, cfg.capsule, com)
        y = out[k]
        y[0:3] = omega + cfg.gyro_bias
        y[3:6] = R_cap.T @ (acc - np.asarray(model.gravity)) + cfg.accel_bias
        y[6:9] = euler_321(R_cap)
        y[9:12] = p_cap - cfg.gps_origin
        y[12:15] = ac.point_velocity(data, cfg.capsule, com)
        R_can, _ = data.oMi[cfg.canopy]
        R_rel = R_cap.T @ R_can @ cfg.canopy_axes
        p_rel = R_cap.T @ (ac.point_position(data, cfg.canopy, cfg.canopy_cg) - p_cap)
        uv = opencv_pixels(true, p_rel + markers @ R_rel.T)
        y[18:26] = uv.ravel()
        if not cfg.camera == cfg.camera_true:   # what a tracker derives from the pixels
            fix = cal.canopy_pose_from_pixels(uv, markers)
            R_rel, p_rel = fix.R_rel, fix.p_rel
        y[15:18] = p_rel[0] - cfg.xm_ref, p_rel[1] - cfg.ym_ref, np.arctan2(R_rel[1, 0], R_rel[0, 0])
    return out
