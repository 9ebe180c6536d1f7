"""alexcore track: the canopy markers and relative motion from the on-board video."""


def add_parser(sub):
    p = sub.add_parser("track", help="track the canopy markers in an on-board video: u1..v4, xm, ym, psi_rel")
    p.add_argument("video", help="on-board video (e.g. NAME.mp4)")
    p.add_argument("--record", required=True, help="the flight record's JSON (camera model, marker layout)")
    p.add_argument("--out", required=True, help="CSV to write: t, u1..v4, xm, ym, psi_rel, quality, ...")
    p.add_argument("--plot", help="also write a PNG of xm, ym, psi_rel and the quality flags")
    p.set_defaults(func=run)


def run(args):
    from alexcore.atomic import atomic_outputs, prepare_output
    from alexcore.progress import say
    from alexcore.records.record import read_json
    from alexcore.reconstruction.video import COASTED, LOST, TRACKED, track
    from alexcore.reports.video import plot_track
    outputs = [prepare_output(args.out)] + ([prepare_output(args.plot)] if args.plot is not None else [])
    if len({p.resolve() for p in outputs}) < len(outputs):
        raise ValueError(f"track: --out and --plot name the same file {args.out}")
    meta = read_json(args.record)

    def progress(done, total):
        say(f"track: frame {done}/{total}")

    df = track(args.video, meta, progress=progress)
    with atomic_outputs(*outputs) as temps:   # the CSV and the plot appear together or not at all
        df.to_csv(temps[0], index=False, float_format="%.7g")
        if args.plot is not None:
            plot_track(df, temps[1])
    q = df["quality"].value_counts()
    good = df["quality"] == TRACKED
    print(f"{args.out}: {len(df)} frames, {q.get(TRACKED, 0)} tracked, {q.get(COASTED, 0)} coasted, "
          f"{q.get(LOST, 0)} lost; PnP residual {df.loc[good, 'reprojection_px'].median():.3f} px (median), "
          f"pair yaw disagreement {df.loc[good, 'pair_dpsi'].abs().max():.4f} rad (max)")
    if args.plot is not None:
        print(f"{args.plot}: plot written")

