"""The installed product: a light `import alexcore`, one version, the command line's
--version and --workers, the optional Dask dependency, no data looked up outside the package."""
import json
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import alexcore as ac
from alexcore import parallel
from alexcore.cli import build_parser, main

HEAVY = ("cv2", "pandas", "matplotlib", "scipy")


def _fresh(code: str, **env) -> str:
    """stdout of code run in a new interpreter (this one's sys.path, so the same alexcore)."""
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path), **env})
    return run.stdout


def test_import_alexcore_loads_no_heavy_library():
    loaded = json.loads(_fresh(f"import sys, json, alexcore as ac; ac.rnea; ac.alex_model(); ac.StateSpaceModel; "
                               f"print(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))"))
    assert loaded == []


def test_import_alexcore_reads_no_settings_file_and_a_missing_one_is_named():
    """Settings are read on first use (alexcore.config), not when a module is imported."""
    assert _fresh("import alexcore; from alexcore.config import settings; print(settings.cache_info().currsize)") == "0\n"
    from alexcore.config import settings
    assert settings("fitting") is settings("fitting")   # read once
    with pytest.raises(ValueError, match=r"data/nonexistent.toml: no such settings file"):
        settings("nonexistent")


def test_lazy_names_load_on_first_use():
    loaded = json.loads(_fresh("import sys, json, alexcore as ac; ac.read_record; "
                               "print(json.dumps(sorted(m for m in ('pandas', 'cv2', 'matplotlib') if m in sys.modules)))"))
    assert loaded == ["pandas"]
    assert ac.read_record is ac.records.record.read_record and ac.track is ac.reconstruction.video.track
    assert set(ac.__all__) <= set(dir(ac))
    with pytest.raises(AttributeError, match="no attribute 'no_such_name'"):
        ac.no_such_name


def test_the_command_line_builds_its_parser_without_heavy_libraries():
    loaded = json.loads(_fresh(f"import sys, json; from alexcore.cli import build_parser; build_parser(); "
                               f"print(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))"))
    assert loaded == []


def test_simulate_loads_neither_opencv_nor_matplotlib_nor_scipy(tmp_path):
    """Each command imports what it uses: a simulated flight needs pandas (records), not the rest."""
    code = (f"import sys, json; from alexcore.cli import main; "
            f"main(['simulate', '--card', 'trim', '--duration', '2', '--out', {str(tmp_path / 'sim')!r}]); "
            f"print(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))")
    assert json.loads(_fresh(code).splitlines()[-1]) == ["pandas"]
    assert (tmp_path / "sim.csv").is_file()


def test_one_version(capsys):
    from importlib.metadata import version
    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.strip() == f"alexcore {ac.__version__}"
    checkout = Path(__file__).resolve().parents[1]
    config = tomllib.loads((checkout / "pyproject.toml").read_text())
    assert "version" in config["project"]["dynamic"]
    assert config["tool"]["scikit-build"]["metadata"]["version"]["input"] == "python/alexcore/_version.py"
    if checkout not in Path(ac.__file__).resolve().parents:   # the installed package: its metadata agrees
        assert version("alexcore") == ac.__version__


def test_workers_default_to_the_cores_this_process_may_use():
    assert parallel.available_cores() == len(os.sched_getaffinity(0))
    assert parallel.worker_processes(None, 100) == parallel.available_cores()
    assert parallel.worker_processes(3, 2) == 2 and parallel.worker_processes(None, 0) == 1
    parser = build_parser()
    assert parser.parse_args(["fit", "r", "--out", "d", "--workers", "3"]).workers == 3
    assert parser.parse_args(["study", "rigid", "--out", "d"]).workers is None


@pytest.mark.parametrize("bad", ["0", "-2", "two"])
def test_workers_must_be_a_positive_count(bad, capsys):
    with pytest.raises(SystemExit):
        build_parser().parse_args(["study", "rigid", "--out", "d", "--workers", bad])
    assert "--workers: expected a positive integer" in capsys.readouterr().err


def test_missing_dask_is_one_clear_line():
    # dask blocked in a fresh interpreter, as on an install without the `dask` extra.
    out = _fresh("import sys; sys.modules['dask'] = None\n"
                 "from alexcore.parallel import MissingDependency, require_dask\n"
                 "try:\n    require_dask()\nexcept MissingDependency as e:\n    print(e)")
    assert "pip install 'alexcore[dask]'" in out and out.count("\n") == 1
    assert issubclass(parallel.MissingDependency, RuntimeError)   # the CLI prints it as an error line


def test_reconstruction_looks_for_records_only_where_told(tmp_path, shared, monkeypatch):
    from alexcore.reconstruction.flight_path import resolve_record
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("ALEXCORE_SHARED", raising=False)
    with pytest.raises(ac.ModelError, match="set ALEXCORE_SHARED"):
        resolve_record("dev_nominal_train")
    dev = shared / "flight-data" / "dev"
    assert resolve_record("dev_nominal_train", data_dir=dev) == dev / "dev_nominal_train.csv"
    monkeypatch.setenv("ALEXCORE_SHARED", str(shared))
    assert resolve_record("dev_nominal_train") == dev / "dev_nominal_train.csv"


def _setup_interpreter(python: str, tmp_path) -> str:
    """PY as scripts/env.sh (setup.sh, test.sh) chooses it with `python` as the python3 on PATH."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir(exist_ok=True)
    (bin_dir / "python3").write_text(f'#!/bin/sh\nexec "{python}" "$@"\n')
    (bin_dir / "python3").chmod(0o755)
    root = Path(__file__).resolve().parents[1]
    run = subprocess.run(["bash", "-c", "source scripts/env.sh && echo \"$PY\""], cwd=root, capture_output=True,
                         text=True, check=True, env={**os.environ, "PATH": f"{bin_dir}{os.pathsep}{os.environ['PATH']}"})
    return run.stdout.strip()


def test_setup_uses_this_interpreter(tmp_path):
    # alexcore is importable here, so pip could install into it: no venv of the checkout's own.
    assert _setup_interpreter(sys.executable, tmp_path) == "python3"


def test_setup_makes_a_venv_where_python3_is_externally_managed(tmp_path):
    """PEP 668 (Debian's /usr/bin/python3): the package goes into the checkout's .venv."""
    debian = Path("/usr/bin/python3")
    stdlib = subprocess.run([str(debian), "-c", "import sysconfig; print(sysconfig.get_path('stdlib'))"],
                            capture_output=True, text=True, check=True).stdout.strip()
    managed = (Path(stdlib) / "EXTERNALLY-MANAGED").exists()
    root = Path(__file__).resolve().parents[1]
    assert _setup_interpreter(str(debian), tmp_path) == (str(root / ".venv/bin/python") if managed else "python3")
