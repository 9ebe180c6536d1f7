"""Video tracking: the camera model against OpenCV and against itself, and the
tracker on the dev video against the record's video channels."""
import dataclasses
import json

import cv2
import numpy as np
import pandas as pd
import pytest

import alexcore as ac
from alexcore.reconstruction.camera import trim_offset
from alexcore.cli import main as cli_main
from alexcore.reconstruction.video import UV_COLUMNS
from conftest import SHARED

STEM = "flight-data/dev/dev_nominal_holdout"


def uv_of(df):
    return df[UV_COLUMNS].to_numpy().reshape(-1, 4, 2)


@pytest.fixture(scope="module")
def record():
    """The record's JSON and its 25 Hz video rows (every second row of the CSV)."""
    assert SHARED.is_dir(), f"shared data not found at {SHARED} (set ALEXCORE_SHARED)"
    meta = json.loads((SHARED / f"{STEM}.json").read_text())
    rows = pd.read_csv(SHARED / f"{STEM}.csv")
    return meta, rows.iloc[::2].reset_index(drop=True)


@pytest.fixture(scope="module")
def tracked(record):
    """The whole dev video, tracked once per session."""
    return ac.track(SHARED / f"{STEM}.mp4", record[0])


@pytest.fixture(scope="module")
def clip(record, tmp_path_factory):
    """The video's first 60 frames as a file of their own, with the record's rows."""
    path = tmp_path_factory.mktemp("video") / "clip.mp4"
    cap = cv2.VideoCapture(str(SHARED / f"{STEM}.mp4"))
    out = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), 25.0, (640, 480))
    for _ in range(60):
        ok, frame = cap.read()
        assert ok
        out.write(frame)
    out.release()
    cap.release()
    return path, record[1].iloc[:60]


@pytest.fixture(scope="module")
def camera(record):
    return ac.Camera.from_record_meta(record[0]), ac.markers_from_record_meta(record[0])


def random_poses(rng, n):
    """Canopy poses around trim: rigging pitch −12°, ±0.3 rad attitude, ±0.5 m offsets."""
    R = np.array([ac.rotation_rpy(*(rng.uniform(-0.3, 0.3, 3) + [0, np.radians(-12), 0])) for _ in range(n)])
    p = np.array([trim_offset()[0], 0.0, -5.35]) + rng.uniform(-0.5, 0.5, (n, 3))
    return R, p


# --- camera model ---------------------------------------------------------

def test_projection_matches_opencv(camera, rng):
    cam, markers = camera
    cam = dataclasses.replace(cam, k1=-0.2, k2=0.04)
    R, p = random_poses(rng, 50)
    uv = ac.pixels_from_relative_pose(cam, markers, R, p)
    points = p[:, None, :] + markers @ np.swapaxes(R, 1, 2)            # markers in capsule axes
    X = (points - cam.c_mount) @ cam.R_mount                            # camera axes
    ref = cv2.projectPoints(X.reshape(-1, 3), np.zeros(3), np.zeros(3), cam.K, cam.dist_coeffs)[0]
    assert np.abs(uv.reshape(-1, 2) - ref.reshape(-1, 2)).max() < 1e-9
    assert np.all(np.isnan(cam.project(np.array([[0.0, 0.0, 1.0]]))))  # below the camera: behind it


def test_lens_distortion_round_trip(camera, rng):
    cam = dataclasses.replace(camera[0], k1=-0.2, k2=0.04)
    uv = rng.uniform([0, 0], [640, 480], (200, 2))
    xy = cam.normalised(uv)
    rays = np.column_stack([xy, np.ones(len(xy))]) @ cam.R_mount.T    # viewing rays in capsule axes
    assert np.abs(cam.project(cam.c_mount + rays) - uv).max() < 1e-9
    ref = cv2.undistortPoints(uv.reshape(-1, 1, 2), cam.K, cam.dist_coeffs, None, np.eye(3), np.eye(3),
                              (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-14))
    assert np.abs(ref.reshape(-1, 2) - xy).max() < 1e-8


@pytest.mark.parametrize("k1, k2", [(0.0, 0.0), (-0.2, 0.04)])
def test_pnp_round_trip_on_synthetic_poses(camera, rng, k1, k2):
    cam, markers = camera
    cam = dataclasses.replace(cam, k1=k1, k2=k2)
    R, p = random_poses(rng, 100)
    for Ri, pi in zip(R, p):
        uv = ac.pixels_from_relative_pose(cam, markers, Ri, pi)
        fix = cam.canopy_pose_from_pixels(uv, markers)
        # With distortion, OpenCV's Levenberg–Marquardt stops at ~1e-6 px.
        assert fix.reprojection_px < 1e-5
        assert np.abs(fix.R_rel - Ri).max() < 1e-6 and np.abs(fix.p_rel - pi).max() < 1e-6
        assert np.allclose(cam.pair_yaws(uv, markers, fix), ac.relative_motion(Ri, pi)[2], atol=1e-6)


def test_relative_motion_definition():
    R = ac.rotation_rpy(0.1, np.radians(-12), 0.25)
    xm, ym, psi = ac.relative_motion(R, np.array([0.3, -0.2, -5.3]))
    assert (xm, ym) == pytest.approx((0.3 - 0.112, -0.2)) and psi == pytest.approx(0.25)


def test_pair_disagreement_reveals_unmodelled_distortion(camera):
    cam, markers = camera
    R, p = ac.rotation_rpy(0.05, np.radians(-12), 0.2), np.array([0.2, 0.3, -5.35])
    uv = ac.pixels_from_relative_pose(dataclasses.replace(cam, k1=-0.2, k2=0.04), markers, R, p)
    fix = cam.canopy_pose_from_pixels(uv, markers)
    front, rear = cam.pair_yaws(uv, markers, fix)
    assert abs(front - rear) > 1e-3          # well above the ~4e-4 rad scatter on the dev video


def test_pnp_on_record_pixels_gives_record_channels(record, camera):
    """The record's xm, ym, psi_rel are the PnP pose of its own u1..v4."""
    _, rows = record
    cam, markers = camera
    rows = rows.dropna(subset=UV_COLUMNS)
    fixes = [cam.canopy_pose_from_pixels(uv, markers) for uv in uv_of(rows)]
    ours = np.stack(ac.relative_motion(np.array([f.R_rel for f in fixes]), np.array([f.p_rel for f in fixes])), -1)
    # The CSV holds 6 significant digits.
    assert np.abs(ours - rows[["xm", "ym", "psi_rel"]].to_numpy()).max() < 1e-4


def test_record_meta_errors(record):
    meta = dict(record[0])
    with pytest.raises(ac.ModelError, match="camera.fx"):
        ac.Camera.from_record_meta({**meta, "camera": {k: v for k, v in meta["camera"].items() if k != "fx"}})
    with pytest.raises(ac.ModelError, match="markers_canopy_m"):
        ac.markers_from_record_meta({**meta, "markers_canopy_m": [[0, 0, 0]]})


# --- the default detector on rendered frames --------------------------------

def rendered_frame(rng, supersample=8, size=(200, 150)):
    """Four marker discs (radius 4.5 px) at known sub-pixel centres on the canopy's red,
    anti-aliased by drawing 8 times larger and averaging down."""
    det = ac.ColorBlobDetector.from_config()
    w, h = size
    big = np.empty((h * supersample, w * supersample, 3), np.uint8)
    big[:] = (36, 67, 197)
    centres = np.array([[50, 100], [150, 100], [50, 50], [150, 50]]) + rng.uniform(-5, 5, (4, 2))
    for k, c in enumerate(centres):
        cb = ((c + 0.5) * supersample - 0.5) * 16          # pixel centres at integers; 4 fractional bits
        cv2.circle(big, tuple(int(round(x)) for x in cb), int(4.5 * supersample * 16),
                   tuple(int(x) for x in det.colors[k]), -1, lineType=cv2.LINE_AA, shift=4)
    return cv2.resize(big, size, interpolation=cv2.INTER_AREA), centres


def test_detector_sub_pixel_accuracy(rng):
    det = ac.ColorBlobDetector.from_config()
    errors = []
    for _ in range(20):
        frame, centres = rendered_frame(rng)
        errors.append(det(frame, None) - centres)                                    # whole-frame search
        errors.append(det(frame, centres + rng.uniform(-4, 4, (4, 2))) - centres)    # window search
    errors = np.array(errors)
    assert np.sqrt(np.mean(errors**2)) < 0.05 and np.abs(errors).max() < 0.1


def test_detector_finds_nothing_in_a_washed_out_frame(rng):
    """The record's dropouts are over-exposed frames: markers pastel, canopy near white."""
    frame, centres = rendered_frame(rng)
    washed = (0.3 * frame + 0.7 * np.array([235, 228, 240])).astype(np.uint8)
    det = ac.ColorBlobDetector.from_config()
    assert np.all(np.isnan(det(washed, None))) and np.all(np.isnan(det(washed, centres)))


# --- tracking the dev video -------------------------------------------------

def test_tracked_pixels_match_record(record, tracked):
    _, rows = record
    good = tracked["quality"] == ac.TRACKED
    # Every frame for which the record has pixels is tracked, and no other.
    assert np.array_equal(good.to_numpy(), rows["u1"].notna().to_numpy())
    diff = tracked.loc[good, UV_COLUMNS].to_numpy() - rows.loc[good, UV_COLUMNS].to_numpy()
    rms = np.sqrt(np.mean(diff**2, axis=0))
    assert np.all(rms <= 1.5), dict(zip(UV_COLUMNS, rms))


def test_frames_aligned_with_record_rows(record, tracked):
    _, rows = record
    assert np.allclose(tracked["t"], rows["t"], atol=1e-9)
    good = tracked["quality"] == ac.TRACKED
    ours = tracked.loc[good, UV_COLUMNS].to_numpy()

    def rms(lag):
        return np.sqrt(np.nanmean((ours - rows[UV_COLUMNS].shift(-lag).loc[good].to_numpy()) ** 2))
    assert rms(0) < 0.9 * min(rms(-1), rms(1))


def test_dropouts_flagged_not_invented(record, tracked):
    _, rows = record
    dropout = rows["u1"].isna().to_numpy()
    assert dropout.sum() > 0
    lost = tracked[dropout]
    assert np.all(lost["quality"] != ac.TRACKED)
    assert lost[[*UV_COLUMNS, "xm", "ym", "psi_rel", "pair_dpsi"]].isna().all().all()
    # The first frame after each dropout is tracked again (re-acquisition).
    ends = np.flatnonzero(dropout[:-1] & ~dropout[1:]) + 1
    assert np.all(tracked["quality"].to_numpy()[ends] == ac.TRACKED)


def test_relative_motion_matches_record(record, tracked, camera, rng):
    """xm, ym, psi_rel agree with the record's to within what its 1 px pixel noise explains.

    The record's channels are the PnP pose of pixels with 1 px noise (its
    noise_std), ours of pixels with much less. The expected RMS difference is
    the pose scatter that 1 px noise causes, found here by perturbing our
    pixels; allowed is 1.5 times that (the same margin as for the pixels).
    """
    meta, rows = record
    cam, markers = camera
    good = (tracked["quality"] == ac.TRACKED).to_numpy()
    ours = tracked.loc[good, ["xm", "ym", "psi_rel"]].to_numpy()
    theirs = rows.loc[good, ["xm", "ym", "psi_rel"]].to_numpy()
    rms = np.sqrt(np.mean((ours - theirs) ** 2, axis=0))

    sigma_px = meta["noise_std"]["u1"]
    sample = rng.choice(np.flatnonzero(good), 300, replace=False)
    scatter = []
    for uv, ref in zip(uv_of(tracked.iloc[sample]), tracked.iloc[sample][["xm", "ym", "psi_rel"]].to_numpy()):
        fix = cam.canopy_pose_from_pixels(uv + sigma_px * rng.standard_normal(uv.shape), markers)
        scatter.append(np.array(ac.relative_motion(fix.R_rel, fix.p_rel)) - ref)
    expected = np.sqrt(np.mean(np.square(scatter), axis=0))
    assert np.all(rms <= 1.5 * expected), (rms, expected)
    # No bias beyond a tenth of the channels' specified noise.
    spec = np.array([meta["noise_std"][c] for c in ("xm", "ym", "psi_rel")])
    assert np.all(np.abs(np.mean(ours - theirs, axis=0)) < 0.1 * spec)


def test_pair_consistency_on_dev_video(tracked):
    good = tracked["quality"] == ac.TRACKED
    assert tracked.loc[good, "reprojection_px"].max() < 0.5
    assert tracked.loc[good, "pair_dpsi"].abs().max() < 0.005


# --- hooks and robustness, on a short clip ----------------------------------

def test_custom_detector_and_postprocess_hooks(record, clip):
    path, rows = clip
    default = ac.ColorBlobDetector.from_config()
    predictions = []

    def detector(frame, prediction):
        predictions.append(prediction)
        return default(frame, prediction)

    df = ac.track(path, record[0], detector=detector,
                  postprocess=lambda d: d.assign(xm_smooth=d["xm"].rolling(5, center=True).mean()))
    assert len(predictions) == len(df) == 60
    assert predictions[0] is None and all(p.shape == (4, 2) for p in predictions[1:])
    assert "xm_smooth" in df and df["xm_smooth"].notna().sum() == 56
    assert np.sqrt(np.mean((uv_of(df) - uv_of(rows)) ** 2)) < 1.5


def test_detector_finding_nothing_gives_nan_not_values(record, clip):
    df = ac.track(clip[0], record[0], detector=lambda frame, prediction: None)
    assert np.all(df["quality"] == ac.LOST) and df[UV_COLUMNS + ["xm"]].isna().all().all()


def test_markers_in_the_wrong_order_are_not_trusted(record, clip):
    """Markers 1<->4, 2<->3 fit the canopy turned by 180°; 1<->2, 3<->4 fit it upside down."""
    default = ac.ColorBlobDetector.from_config()
    for order in ([3, 2, 1, 0], [1, 0, 3, 2]):
        df = ac.track(clip[0], record[0], detector=lambda frame, prediction: default(frame, None)[order])
        assert np.all(df["quality"] != ac.TRACKED) and df["xm"].isna().all()
        assert df["reprojection_px"].max() < 0.5        # a perfect fit, rejected as implausible


def test_recovers_after_occlusion(record, clip):
    """Marker 2 hidden for 2 frames (the track coasts) and for 10 (it is lost and re-acquired)."""
    path, rows = clip
    hidden = set(range(10, 12)) | set(range(20, 30))
    default = ac.ColorBlobDetector.from_config()
    calls = []

    def occluding(frame, prediction):
        i = len(calls)
        calls.append(i)
        if i in hidden:
            frame = frame.copy()
            u, v = rows[["u2", "v2"]].iloc[i]
            cv2.circle(frame, (int(round(u)), int(round(v))), 9, tuple(int(c) for c in frame[int(v) + 12, int(u)]), -1)
        return default(frame, prediction)

    df = ac.track(path, record[0], detector=occluding)
    q = df["quality"].to_numpy()
    assert np.all(q[sorted(hidden)] != ac.TRACKED) and df.loc[sorted(hidden), "xm"].isna().all()
    assert list(q[10:12]) == [ac.COASTED] * 2 and q[29] == ac.LOST
    visible = np.setdiff1d(np.arange(60), sorted(hidden))
    assert np.all(q[visible] == ac.TRACKED)
    assert np.sqrt(np.mean((uv_of(df)[visible] - uv_of(rows)[visible]) ** 2)) < 1.5


def test_detector_contract_and_frame_rate_are_checked(record, clip):
    with pytest.raises(ac.ModelError, match="shape"):
        ac.track(clip[0], record[0], detector=lambda frame, prediction: np.zeros((3, 2)))
    meta = {**record[0], "channel_rate_hz": {**record[0]["channel_rate_hz"], "u1": 50.0}}
    with pytest.raises(ac.ModelError, match="25 fps"):
        ac.track(clip[0], meta)


def test_cli_writes_csv_whole_or_not_at_all(clip, tmp_path, capsys):
    record_json = SHARED / f"{STEM}.json"
    out = tmp_path / "clip.csv"
    assert cli_main(["track", str(clip[0]), "--record", str(record_json), "--out", str(out),
                     "--plot", str(tmp_path / "clip.png")]) == 0
    df = pd.read_csv(out)
    assert list(df.columns[:12]) == ["t", *UV_COLUMNS, "xm", "ym", "psi_rel"] and len(df) == 60
    assert (tmp_path / "clip.png").stat().st_size > 0
    assert "frame 60/60" in capsys.readouterr().err
    missing = tmp_path / "missing.csv"
    assert cli_main(["track", str(tmp_path / "nope.mp4"), "--record", str(record_json), "--out", str(missing)]) == 2
    assert not missing.exists() and list(tmp_path.glob(".*.tmp")) == []
