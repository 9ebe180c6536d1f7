"""Tracking speed on the dev video, on one core, against decoding alone.

    PYTHONPATH=python python3 bench/bench_tracking.py [--video V.mp4 --record V.json] [--repeat N]

Prints frames per second of decoding only (the baseline: what reading the
video costs anyway), of tracking (decode + detect + PnP + table), their ratio,
the detector's share (timed through the detector hook) and the check of the
target (>= 200 fps at 640x480).
"""
import argparse
import json
import os
import sys
import time
from pathlib import Path

import cv2

TARGET_FPS = 200.0
SHARED = Path(os.environ.get("ALEXCORE_SHARED", Path(__file__).resolve().parents[2] / "shared"))
STEM = SHARED / "flight-data" / "dev" / "dev_nominal_holdout"


def decode_seconds(path):
    cap = cv2.VideoCapture(str(path))
    n, t0 = 0, time.perf_counter()
    while cap.read()[0]:
        n += 1
    cap.release()
    return n, time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--video", default=f"{STEM}.mp4")
    ap.add_argument("--record", default=f"{STEM}.json")
    ap.add_argument("--repeat", type=int, default=2, help="runs of each; the fastest counts")
    args = ap.parse_args()

    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})   # one core
    cv2.setNumThreads(1)
    import alexcore as ac
    meta = json.loads(Path(args.record).read_text())
    default = ac.ColorBlobDetector.from_config()
    detect_s = [0.0]

    def timed_detector(frame, prediction):
        t0 = time.perf_counter()
        uv = default(frame, prediction)
        detect_s[0] += time.perf_counter() - t0
        return uv

    decode, tracking, detect = [], [], []
    for _ in range(args.repeat):
        n, s = decode_seconds(args.video)
        decode.append(s)
        detect_s[0] = 0.0
        t0 = time.perf_counter()
        df = ac.track(args.video, meta, detector=timed_detector)
        tracking.append(time.perf_counter() - t0)
        detect.append(detect_s[0])
        print(f"run: decode {s:.2f} s, track {tracking[-1]:.2f} s", file=sys.stderr)
    if len(df) != n:
        raise SystemExit(f"tracked {len(df)} frames, decoded {n}")
    dec, trk, det = min(decode), min(tracking), min(detect)
    w, h = int(meta["camera"]["width"]), int(meta["camera"]["height"])
    print(f"video: {Path(args.video).name}, {n} frames {w}x{h}, one core, best of {args.repeat}")
    print(f"decode only (baseline): {n / dec:8.1f} fps  ({1e3 * dec / n:.2f} ms/frame)")
    print(f"tracking:               {n / trk:8.1f} fps  ({1e3 * trk / n:.2f} ms/frame; "
          f"detector {1e3 * det / n:.2f}, PnP and the rest {1e3 * (trk - dec - det) / n:.2f})")
    print(f"ratio tracking/decoding time: {trk / dec:.2f}")
    fps = n / trk
    print(f"target >= {TARGET_FPS:.0f} fps: {'met' if fps >= TARGET_FPS else 'NOT met'} ({fps:.0f} fps)")


if __name__ == "__main__":
    main()
