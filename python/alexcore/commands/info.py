"""alexcore info: the model's tree and a benchmark line."""
import time

import numpy as np


def add_parser(sub):
    p = sub.add_parser("info", help="print the model's tree and a benchmark line")
    p.add_argument("--model", help="model file (TOML); default: the built-in ALEX model")
    p.set_defaults(func=run)


def run(args):
    import alexcore as ac
    desc = ac.load_model(args.model) if args.model is not None else ac.alex_model_description()
    m = desc.model
    print(f"model {desc.name}: {m.nbodies} bodies, nq = {m.nq}, nv = {m.nv}, mass = {m.total_mass:.2f} kg")
    names = m.body_names
    for i in range(m.nbodies):
        b = m.body(i)
        parent = names[b["parent"]] if b["parent"] >= 0 else "world"
        print(f"  {b['name']:<10} <- {parent:<10} {b['joint']:<9} nq={b['nq']} nv={b['nv']} m={b['mass']:.2f} kg")
    data = m.create_data()
    rng = np.random.default_rng(0)
    q = ac.integrate(m, ac.neutral(m), 0.1 * rng.standard_normal(m.nv))
    v, a = rng.standard_normal(m.nv), rng.standard_normal(m.nv)
    n = 20000
    t0 = time.perf_counter()
    for _ in range(n):
        ac.rnea(m, data, q, v, a)
    dt = (time.perf_counter() - t0) / n
    print(f"benchmark: rnea {dt * 1e6:.2f} us per call from Python (C++ timings: bench/)")
