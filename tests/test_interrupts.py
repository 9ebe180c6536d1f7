"""Ctrl-C (SIGINT) and SIGTERM during a command: it stops within seconds, with a one-line message and
the shell's status (130, 143), leaves no output and no temporary file, and its worker processes end with it.

Each command runs in a subprocess in a session of its own, so that every process it starts (pool
workers, multiprocessing's resource tracker) can be found in /proc by its session id, also once
orphaned."""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import alexcore
import pytest

PACKAGE_ROOT = str(Path(alexcore.__file__).resolve().parents[1])   # the alexcore this test imports
STOP_WITHIN_S = 3.0


class Command:
    """`alexcore ARGS` started in cwd, its stderr in a file beside cwd (cwd holds only the outputs)."""

    def __init__(self, args, cwd: Path):
        cwd.mkdir(parents=True, exist_ok=True)
        self.stderr = cwd.with_name(cwd.name + ".stderr")
        env = dict(os.environ, PYTHONPATH=os.pathsep.join([PACKAGE_ROOT, os.environ.get("PYTHONPATH", "")]))
        with open(self.stderr, "w") as err:
            self.proc = subprocess.Popen(
                [sys.executable, "-c", "import sys; from alexcore.cli import main; sys.exit(main())", *args],
                cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=err, text=True, start_new_session=True)

    def said(self, text: str) -> bool:
        return text in self.stderr.read_text()


def session_processes(sid: int) -> list[int]:
    """Live processes of session sid (zombies excluded), from /proc/PID/stat."""
    pids = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:   # ended meanwhile
            continue
        state, session = fields[0], int(fields[3])
        if session == sid and state != "Z":
            pids.append(int(entry.name))
    return pids


def wait_until(condition, timeout_s, what):
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            pytest.fail(f"timed out after {timeout_s} s waiting for {what}")
        time.sleep(0.05)


def stop(command: Command, signum):
    """Send signum; the status, stderr and seconds until the process ended."""
    proc = command.proc
    sent = time.monotonic()
    proc.send_signal(signum)
    try:
        proc.wait(timeout=30)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        pytest.fail(f"still running 30 s after signal {signum}")
    return proc.returncode, command.stderr.read_text(), time.monotonic() - sent


def assert_stopped(command: Command, signum, name):
    status, err, elapsed = stop(command, signum)
    word = "interrupted" if signum == signal.SIGINT else "terminated"
    assert status == 128 + signum, err
    assert elapsed < STOP_WITHIN_S, f"took {elapsed:.1f} s to stop"
    assert err.strip().splitlines()[-1] == f"alexcore {name}: {word}", err
    assert "Traceback" not in err, err
    # Ended workers may take a moment to be reaped; none may be left.
    sid = command.proc.pid
    deadline = time.monotonic() + STOP_WITHIN_S
    while session_processes(sid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert session_processes(sid) == [], "processes of the command outlived it"
    return elapsed


def running(command: Command):
    return command.proc.poll() is None


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_signal_stops_a_long_simulation(tmp_path, signum):
    # 3000 s of turbulent flight take minutes: the core must poll for the signal.
    out = tmp_path / "out"
    sim = Command(["simulate", "--card", "A", "--duration", "3000", "--effects", "turbulence", "--out", "long"], out)
    wait_until(lambda: sim.said("simulate: flying") or not running(sim), 120, "the integration to start")
    time.sleep(1.0)
    assert running(sim), sim.stderr.read_text()
    assert_stopped(sim, signum, "simulate")
    assert list(out.iterdir()) == []


@pytest.fixture(scope="module")
def short_record(tmp_path_factory):
    d = tmp_path_factory.mktemp("record") / "out"
    sim = Command(["simulate", "--card", "A", "--duration", "20", "--seed", "3", "--out", "r"], d)
    assert sim.proc.wait(timeout=300) == 0, sim.stderr.read_text()
    return d / "r"


def test_sigterm_while_fit_writes_leaves_no_temporary(tmp_path, short_record):
    # SIGTERM once the outputs' temporaries exist (fit.png is being drawn): they go, no fit.json appears.
    out = tmp_path / "fit"
    fit = Command(["fit", str(short_record), "--params", "Cnda", "--out", str(out)], tmp_path / "cwd")
    wait_until(lambda: any(out.glob(".fit.json.*.tmp")) or not running(fit), 300, "fit's temporary outputs")
    assert running(fit), fit.stderr.read_text()
    assert_stopped(fit, signal.SIGTERM, "fit")
    assert list(out.iterdir()) == []


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_signal_ends_a_study_and_its_workers(tmp_path, signum):
    out = tmp_path / "out"
    study = Command(["study", "doubling", "--workers", "2", "--out", "study"], out)
    # The pool's workers are at work (a first flight has ended) or at least started.
    wait_until(lambda: study.said("[1/") or not running(study), 300, "the study's first flight")
    assert running(study), study.stderr.read_text()
    assert len(session_processes(study.proc.pid)) >= 3, "no worker processes to end"
    assert_stopped(study, signum, "study")
    assert not (out / "study").exists() or list((out / "study").iterdir()) == []


def test_sigint_during_fit_iterations_stops_it(tmp_path, short_record):
    # Inside the C++ estimator: the sensitivity runs on their threads stop with the main one.
    out = tmp_path / "fit"
    fit = Command(["fit", str(short_record), "--params", "Cnda,Cnr,Clda", "--out", str(out)], tmp_path / "cwd")
    wait_until(lambda: fit.said("[fit] iteration   1") or not running(fit), 300, "the fit's iterations")
    assert running(fit), fit.stderr.read_text()
    assert_stopped(fit, signal.SIGINT, "fit")
    assert not out.exists() or list(out.iterdir()) == []
