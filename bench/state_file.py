"""The files of the C++ benchmarks, written from Python (the reader is bench/state_file.hpp): one
line of numbers per vector, an input table, and bench_dae run on a system with them."""
import subprocess
import tempfile
from pathlib import Path

import alexcore as ac

BENCH_DAE = Path(__file__).resolve().parents[1] / "build/bench/bench_dae"


def vectors_text(vectors) -> str:
    """One line per vector, each number written exactly."""
    return "".join(" ".join(repr(float(x)) for x in y) + "\n" for y in vectors)


def inputs_text(table: ac.InputTable) -> str:
    """A line of channel names, then "t u_1 ... u_n" per sample."""
    return " ".join(table.names) + "\n" + vectors_text([tk, *uk] for tk, uk in zip(table.t, table.u))


def run_bench_dae(system, q0, v0, params, duration: float, inputs: ac.InputTable | None = None) -> str | None:
    """bench_dae's report line for this system from (q0, v0) with these parameters (and inputs;
    none: every input held at zero), or None when the executable is not built."""
    if not BENCH_DAE.exists():
        return None
    with tempfile.TemporaryDirectory() as d:
        args = [str(BENCH_DAE), f"{d}/run.system", f"{d}/start.state", str(float(duration))]
        (Path(d) / "run.system").write_text(ac.serialize_system(system))
        (Path(d) / "start.state").write_text(vectors_text((q0, v0, params)))
        if inputs is not None:
            (Path(d) / "run.inputs").write_text(inputs_text(inputs))
            args.append(f"{d}/run.inputs")
        return subprocess.run(args, check=True, capture_output=True, text=True).stdout.strip()
