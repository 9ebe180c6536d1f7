"""The same command with the same seed writes byte-identical records and JSON, in separate processes
(with different hash seeds, so that no set or dict order of a process leaks into an output)."""
import os
import subprocess
import sys
from pathlib import Path

import alexcore

PACKAGE_ROOT = str(Path(alexcore.__file__).resolve().parents[1])


def alexcore_cli(args, cwd, hash_seed):
    env = dict(os.environ, PYTHONHASHSEED=str(hash_seed),
               PYTHONPATH=os.pathsep.join([PACKAGE_ROOT, os.environ.get("PYTHONPATH", "")]))
    done = subprocess.run([sys.executable, "-c", "import sys; from alexcore.cli import main; sys.exit(main())", *args],
                          cwd=cwd, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr


def outputs(d: Path) -> dict:
    return {p.relative_to(d).as_posix(): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}


def test_simulate_and_fit_are_byte_identical_from_run_to_run(tmp_path):
    runs = []
    for k in range(2):
        d = tmp_path / f"run{k}"
        d.mkdir()
        # Relative paths: the outputs may name the record, not the directory of the run.
        alexcore_cli(["simulate", "--card", "A", "--duration", "20", "--seed", "7", "--effects", "turbulence",
                      "--out", "rec"], d, hash_seed=k)
        alexcore_cli(["fit", "rec", "--params", "Cnda,Cnr", "--out", "fit"], d, hash_seed=k + 10)
        runs.append(outputs(d))
    assert sorted(runs[0]) == ["fit/fit.json", "fit/fit.png", "rec.csv", "rec.json", "rec.truth.json"]
    for name in runs[0]:
        assert runs[0][name] == runs[1][name], f"{name} differs between two runs"
