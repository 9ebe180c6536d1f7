"""alexcore modes: natural modes of the ALEX mechanism."""
import json
import sys


def add_parser(sub):
    p = sub.add_parser("modes", help="natural modes (frequency, damping, label) about an equilibrium")
    p.add_argument("--model", help="model file (TOML); default: the built-in ALEX model")
    p.add_argument("--json", metavar="FILE", help="write the modes as JSON [{freq_hz, damping, label, ...}]")
    p.set_defaults(func=run)


def run(args):
    from ..atomic import atomic_outputs
    from ..modes import modes, suspended_equilibrium
    from ..system import load_system
    desc = load_system(args.model)
    mechanism = desc.parameter_sets.get("mechanism", {})
    held, st = suspended_equilibrium(desc, mechanism)
    result = modes(held, st["q"], params=mechanism)
    print(f"{'f [Hz]':>8} {'damping':>8}  label   (suspended: canopy held, gravity, no aerodynamics)")
    for mo in result:
        print(f"{mo['freq_hz']:8.3f} {mo['damping']:8.3f}  {mo['label']}")
    if args.json:
        with atomic_outputs(args.json) as (path,):
            path.write_text(json.dumps(result, indent=1))
        print(f"wrote {args.json}", file=sys.stderr)
