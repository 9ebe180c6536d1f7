"""alexcore modes: natural modes of ALEX, in glide trim or suspended."""
import json
import sys


def add_parser(sub):
    p = sub.add_parser("modes", help="natural modes (frequency, damping, label) about trim or a suspended equilibrium")
    p.add_argument("--model", help="model file (TOML); default: the built-in ALEX model")
    p.add_argument("--condition", choices=["trim", "suspended"], default="trim",
                   help="trim: steady glide with aerodynamics (default); suspended: canopy held, gravity only")
    p.add_argument("--json", metavar="FILE", help="write the modes as JSON [{freq_hz, damping, label, ...}]")
    p.set_defaults(func=run)


def run(args):
    from ..atomic import atomic_outputs, prepare_output
    from ..mechanics.flight import Flight
    from ..mechanics.modes import modes, suspended_equilibrium, trim_modes
    from ..mechanics.system import load_system
    if args.json is not None:
        prepare_output(args.json)
    if args.condition == "trim":
        result = trim_modes(Flight.build(model_file=args.model))
        title = "glide trim, aerodynamics on"
    else:
        desc = load_system(args.model)
        mechanism = desc.parameter_sets.get("mechanism", {})
        held, st = suspended_equilibrium(desc, mechanism)
        result = modes(held, st.q, params=mechanism)
        title = "suspended: canopy held, gravity, no aerodynamics"
    print(f"{'f [Hz]':>8} {'damping':>8}  label   ({title})")
    for mo in result:
        print(f"{mo['freq_hz']:8.3f} {mo['damping']:8.3f}  {mo['label']}")
    if args.json is not None:
        with atomic_outputs(args.json) as (path,):
            path.write_text(json.dumps(result, indent=1))
        print(f"wrote {args.json}", file=sys.stderr)
