"""alexcore reconstruct: flight-path reconstruction of a record (EKF + RTS)."""


def add_parser(sub):
    p = sub.add_parser("reconstruct", help="estimate IMU biases, wind and the trajectory of a flight record")
    p.add_argument("name", help="record NAME (looked up in --data, then $ALEXCORE_SHARED/flight-data/*/) or path to NAME.csv")
    p.add_argument("--out", default=".", help="output directory (default: .)")
    p.add_argument("--data", help="directory holding the record")
    p.add_argument("--scale-factors", action="store_true", help="also estimate IMU scale factors")
    p.set_defaults(func=run)


def run(args):
    import sys

    from alexcore.atomic import prepare_output
    from alexcore.keys import check_name
    from alexcore.reconstruction.flight_path import reconstruct, write_reconstruction
    from alexcore.records.record import RecordError
    check_name(args.name, "record", RecordError)
    if args.data is not None:
        check_name(args.data, "--data", RecordError)
    prepare_output(args.out, directory=True)
    options = {"estimate_scale_factors": True} if args.scale_factors else None
    r = reconstruct(args.name, options, data_dir=args.data)
    print(f"reconstructed {r.name}: {len(r.channels)} samples in {r.elapsed_s:.3f} s", file=sys.stderr)
    w = r.wind
    print(f"wind  N {w['n']:+.2f} ± {w['std_n']:.2f}  E {w['e']:+.2f} ± {w['std_e']:.2f} m/s "
          f"({w['speed']:.2f} m/s from {w['from_deg']:.0f} deg)")
    a = r.airspeed
    print(f"airspeed  {a['mean']:.2f} m/s (range {a['min']:.2f} .. {a['max']:.2f}, σ {a['std']:.2f})")
    for title, table in (("bias", r.biases), ("scale factor", r.scale_factors)):
        for c, (v, s) in table.items():
            print(f"{title:<12} {c:<3} {v:+.5f} ± {s:.5f}")
    for c, st in r.innovation_stats.items():
        kind = " (pseudo-measurement)" if st["pseudo"] else ""
        kind += f", {st['rejected']} rejected by the gate" if st["rejected"] else ""
        print(f"innovation {c:<6} rms {st['rms']:.4f}  predicted {st['predicted_rms']:.4f}  "
              f"normalized {st['normalized_rms']:.2f}{kind}")
    for pair, rho in sorted(r.correlations.items(), key=lambda kv: -abs(kv[1])):
        print(f"correlated   {pair:<22} {rho:+.2f}")
    for kind, path in write_reconstruction(r, args.out).items():
        print(f"wrote {kind}: {path}")
