"""alexcore track: the canopy markers and relative motion from the on-board video."""
import json
import os
import sys
import tempfile
from pathlib import Path


def add_parser(sub):
    p = sub.add_parser("track", help="track the canopy markers in an on-board video: u1..v4, xm, ym, psi_rel")
    p.add_argument("video", help="on-board video (e.g. NAME.mp4)")
    p.add_argument("--record", required=True, help="the flight record's JSON (camera model, marker layout)")
    p.add_argument("--out", required=True, help="CSV to write: t, u1..v4, xm, ym, psi_rel, quality, ...")
    p.add_argument("--plot", help="also write a PNG of xm, ym, psi_rel and the quality flags")
    p.set_defaults(func=run)


def run(args):
    from alexcore.video import COASTED, LOST, TRACKED, track
    try:
        meta = json.loads(Path(args.record).read_text())
    except json.JSONDecodeError as e:
        raise ValueError(f"{args.record}: not valid JSON ({e})") from None

    def progress(done, total):
        print(f"track: frame {done}/{total}", file=sys.stderr, flush=True)

    df = track(args.video, meta, progress=progress)
    out = Path(args.out)
    fd, tmp = tempfile.mkstemp(dir=out.parent or ".", prefix=f".{out.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            df.to_csv(f, index=False, float_format="%.7g")
        os.replace(tmp, out)
    except BaseException:
        os.unlink(tmp)
        raise
    q = df["quality"].value_counts()
    good = df["quality"] == TRACKED
    print(f"{out}: {len(df)} frames, {q.get(TRACKED, 0)} tracked, {q.get(COASTED, 0)} coasted, "
          f"{q.get(LOST, 0)} lost; PnP residual {df.loc[good, 'reprojection_px'].median():.3f} px (median), "
          f"pair yaw disagreement {df.loc[good, 'pair_dpsi'].abs().max():.4f} rad (max)")
    if args.plot:
        plot(df, args.plot)
        print(f"{args.plot}: plot written")


def plot(df, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(4, 1, sharex=True, figsize=(10, 8))
    for ax, col, unit in zip(axes, ["xm", "ym", "psi_rel"], ["m", "m", "rad"]):
        ax.plot(df["t"], df[col], lw=0.8)
        ax.set_ylabel(f"{col} [{unit}]")
    axes[3].step(df["t"], df["quality"], where="mid", lw=0.8)
    axes[3].set_yticks([0, 1, 2], ["tracked", "coasted", "lost"])
    axes[3].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
