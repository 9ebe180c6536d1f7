"""Tracking the four canopy markers through the on-board video.

``track`` reads the video frame by frame, asks a detector for the markers'
pixels near the tracker's prediction, gates them, solves the canopy pose by
PnP and writes the record's video channels (t, u1..v4, xm, ym, psi_rel) with a
quality flag per frame. Frames it cannot trust hold NaN: nothing is made up.
The detector and a post-processing step are hooks (see docs/video.md).
"""
from __future__ import annotations

from typing import Callable

import cv2
import numpy as np
import pandas as pd

from .._core import ModelError
from ..config import settings
from .camera import Camera, markers_from_record_meta, relative_motion

# Per-frame quality flags.
TRACKED = 0     # four markers measured, gated and consistent with one canopy pose
COASTED = 1     # no trusted fix; the track goes on by prediction (outputs NaN)
LOST = 2        # no trusted fix for too long; the detector searches the whole frame (outputs NaN)

UV_COLUMNS = [f"{a}{k}" for k in range(1, 5) for a in "uv"]
COLUMNS = ["t", *UV_COLUMNS, "xm", "ym", "psi_rel", "quality", "reprojection_px", "pair_dpsi"]

Detector = Callable[[np.ndarray, "np.ndarray | None"], "np.ndarray | None"]


class ColorBlobDetector:
    """The default detector: each marker is a compact blob of its own colour.

    A pixel belongs to marker k if each BGR channel lies within ``tolerance``
    of the marker's colour. Near a prediction only a window is searched, the
    blob nearest the predicted position is taken; without a prediction the
    whole frame is searched and the largest blob is taken. The sub-pixel
    position is the blob's centroid weighted by closeness to the colour
    (tolerance minus the channel distance), which uses the anti-aliased rim.
    """

    def __init__(self, colors_bgr, tolerance, window_half_px, min_area_px, max_area_px):
        self.colors = np.asarray(colors_bgr, dtype=np.int16)
        if self.colors.shape != (4, 3):
            raise ModelError(f"detector: colors_bgr must be 4 BGR triples, got shape {self.colors.shape}")
        self.tolerance = int(tolerance)
        self.lo = np.clip(self.colors - self.tolerance, 0, 255).astype(np.uint8)
        self.hi = np.clip(self.colors + self.tolerance, 0, 255).astype(np.uint8)
        self.half = int(window_half_px)
        self.min_area, self.max_area = int(min_area_px), int(max_area_px)

    @classmethod
    def from_config(cls, **overrides) -> "ColorBlobDetector":
        """The detector configured by data/video.toml [detector], with overrides."""
        return cls(**{**settings("video")["detector"], **overrides})

    def __call__(self, frame: np.ndarray, prediction: np.ndarray | None) -> np.ndarray:
        uv = np.full((4, 2), np.nan)
        h, w = frame.shape[:2]
        for k in range(4):
            if prediction is not None and np.all(np.isfinite(prediction[k])):
                pu, pv = int(round(prediction[k, 0])), int(round(prediction[k, 1]))
                x0, y0 = max(pu - self.half, 0), max(pv - self.half, 0)
                x1, y1 = min(pu + self.half + 1, w), min(pv + self.half + 1, h)
                if x1 - x0 < 3 or y1 - y0 < 3:
                    continue
                uv[k] = self._blob(frame, k, x0, y0, x1, y1, target=(prediction[k, 0] - x0, prediction[k, 1] - y0))
            else:
                uv[k] = self._blob(frame, k, 0, 0, w, h, target=None)
        return uv

    def _blob(self, frame, k, x0, y0, x1, y1, target):
        region = frame[y0:y1, x0:x1]
        mask = cv2.inRange(region, self.lo[k], self.hi[k])
        n, labels, stats, centroids = cv2.connectedComponentsWithStats(mask, connectivity=8)
        if n < 2:
            return np.nan, np.nan
        area = stats[1:, cv2.CC_STAT_AREA]
        left, top = stats[1:, cv2.CC_STAT_LEFT], stats[1:, cv2.CC_STAT_TOP]
        right, bottom = left + stats[1:, cv2.CC_STAT_WIDTH], top + stats[1:, cv2.CC_STAT_HEIGHT]
        # A blob cut by a window's edge may be part of something larger: not a marker.
        inside = (left > 0) & (top > 0) & (right < x1 - x0) & (bottom < y1 - y0) if target is not None else True
        ok = np.flatnonzero((area >= self.min_area) & (area <= self.max_area) & inside)
        if ok.size == 0:
            return np.nan, np.nan
        if target is None:
            j = ok[np.argmax(area[ok])]
        else:
            j = ok[np.argmin(np.sum((centroids[1 + ok] - target) ** 2, axis=1))]
        bx, by, bw, bh = left[j], top[j], right[j] - left[j], bottom[j] - top[j]
        patch = region[by:by + bh, bx:bx + bw].astype(np.int16)
        weight = self.tolerance - np.abs(patch - self.colors[k]).max(axis=2)
        weight = np.where(labels[by:by + bh, bx:bx + bw] == j + 1, np.maximum(weight, 0), 0).astype(float)
        total = weight.sum()
        if total <= 0:
            return np.nan, np.nan
        return (x0 + bx + weight.sum(axis=0) @ np.arange(bw) / total,
                y0 + by + weight.sum(axis=1) @ np.arange(bh) / total)


class _Track:
    """Constant-velocity prediction of the four markers from the last two fixes."""

    def __init__(self, gate_px, gate_growth_px, max_coast_frames):
        self.gate_px, self.gate_growth_px, self.max_coast = gate_px, gate_growth_px, max_coast_frames
        self.fixes: list[tuple[int, np.ndarray]] = []

    def prediction(self, i):
        """(predicted pixels (4, 2), gate px), or (None, None) when the track is lost."""
        if not self.fixes:
            return None, None
        j, uv = self.fixes[-1]
        missed = i - j - 1
        if missed > self.max_coast:
            self.fixes.clear()          # stale: re-acquire without a velocity
            return None, None
        if len(self.fixes) == 2:
            j0, uv0 = self.fixes[0]
            uv = uv + (uv - uv0) * (i - j) / (j - j0)
        return uv, self.gate_px + self.gate_growth_px * missed

    def update(self, i, uv):
        self.fixes = [*self.fixes[-1:], (i, uv)]

    def lost_after(self, i):
        """Whether frame i, missed, ends the track."""
        return not self.fixes or i - self.fixes[-1][0] > self.max_coast


def _frame_rate(record_meta: dict, capture_fps: float, video_path) -> float:
    """The video's frame rate: the record's video-channel rate, checked against the file's."""
    rate = float(record_meta.get("channel_rate_hz", {}).get("u1", capture_fps))
    if rate <= 0 or (capture_fps > 0 and abs(capture_fps - rate) > 1e-3 * rate):
        raise ModelError(f"{video_path}: video at {capture_fps:g} fps but the record's u1 channel "
                         f"is at {rate:g} Hz; frames cannot be matched to the record's rows")
    return rate


def track(video_path, record_meta: dict, detector: Detector | None = None,
          postprocess: Callable[[pd.DataFrame], pd.DataFrame] | None = None,
          progress: Callable[[int, int], None] | None = None) -> pd.DataFrame:
    """Track the canopy markers through a video; one row per frame (see COLUMNS).

    Frame i is at t = i / rate, with rate the record's u1 channel rate (the
    first frame is the record's first row). ``detector(frame_bgr, prediction)``
    returns the four markers' pixels (4, 2) in the order u1..u4 (NaN rows or
    None for not found); ``prediction`` is the tracker's (4, 2) estimate, or
    None when the whole frame must be searched. ``postprocess(df)`` gets the
    finished table and returns the one to keep. ``progress(frames_done,
    frames_total)`` is called as frames are read.
    """
    camera = Camera.from_record_meta(record_meta)
    markers = markers_from_record_meta(record_meta)
    detector = detector or ColorBlobDetector.from_config()
    cfg = settings("video")["tracker"]
    state = _Track(cfg["gate_px"], cfg["gate_growth_px"], cfg["max_coast_frames"])
    trusted = _trust_test(cfg["max_reprojection_px"], cfg["max_abs_psi_rel_rad"])

    cap = cv2.VideoCapture(str(video_path))
    if not cap.isOpened():
        raise OSError(f"{video_path}: cannot open the video")
    try:
        total = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
        rate = _frame_rate(record_meta, cap.get(cv2.CAP_PROP_FPS), video_path)
        rows = []
        i = 0
        while True:
            ok, frame = cap.read()
            if not ok:
                break
            if frame.shape[1] != camera.width or frame.shape[0] != camera.height:
                raise ModelError(f"{video_path}: frame {i} is {frame.shape[1]}x{frame.shape[0]}, "
                                 f"the record's camera {camera.width}x{camera.height}")
            rows.append(_frame_row(i, frame, detector, state, camera, markers, trusted))
            i += 1
            if progress is not None and (i % 250 == 0 or i == total):
                progress(i, total)
    finally:
        cap.release()
    table = np.array(rows, dtype=float).reshape(-1, len(COLUMNS) - 1)
    df = pd.DataFrame(table, columns=COLUMNS[1:])
    df.insert(0, "t", np.arange(len(df)) / rate)
    df["quality"] = df["quality"].astype(np.int8)
    return postprocess(df) if postprocess is not None else df


def _trust_test(max_residual, max_abs_psi):
    """Whether a PnP fix is trusted: small residual, markers facing the camera, plausible twist."""
    def trusted(fix):
        return (fix is not None and fix.reprojection_px <= max_residual and fix.R_rel[2, 2] > 0
                and abs(relative_motion(fix.R_rel, fix.p_rel)[2]) <= max_abs_psi)
    return trusted


def _frame_row(i, frame, detector, state, camera, markers, trusted):
    prediction, gate = state.prediction(i)
    uv = detector(frame, None if prediction is None else prediction.copy())   # the hook may write to it
    uv = np.full((4, 2), np.nan) if uv is None else np.array(uv, dtype=float)
    if uv.shape != (4, 2):
        raise ModelError(f"detector returned shape {uv.shape} for frame {i}; expected (4, 2)")
    if prediction is not None:
        uv[np.linalg.norm(uv - prediction, axis=1) > gate] = np.nan   # NaN rows compare False: stay NaN
    fix = camera.canopy_pose_from_pixels(uv, markers) if np.all(np.isfinite(uv)) else None
    if not trusted(fix):
        quality = LOST if state.lost_after(i) else COASTED
        unmeasured = [np.nan] * (len(UV_COLUMNS) + 3)                         # u1..v4, xm, ym, psi_rel
        return [*unmeasured, quality, np.nan if fix is None else fix.reprojection_px, np.nan]
    state.update(i, uv)
    xm, ym, psi = relative_motion(fix.R_rel, fix.p_rel)
    front, rear = camera.pair_yaws(uv, markers, fix)
    return [*uv.ravel(), xm, ym, psi, TRACKED, fix.reprojection_px, front - rear]
