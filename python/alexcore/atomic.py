"""Whole-or-nothing output files: write to temporary files beside the targets, then os.replace."""
from __future__ import annotations

import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _backup(target: Path, backup: Path) -> None:
    try:
        os.link(target, backup)   # no copy; the old inode survives the replace
    except OSError:
        shutil.copy2(target, backup)


def _commit(temps: list[Path], targets: list[Path]) -> None:
    """Move each temporary onto its target. Several targets form a set (a record's CSV and JSON):
    if one move fails, the targets already moved are put back as they were (new ones removed)."""
    moved: list[tuple[Path, Path | None]] = []
    backups: list[Path] = []
    try:
        for tmp, target in zip(temps, targets):
            backup = None
            if len(targets) > 1 and target.exists():
                backup = tmp.with_name(tmp.name + ".old")
                _backup(target, backup)
                backups.append(backup)
            os.replace(tmp, target)
            moved.append((target, backup))
    except BaseException:
        for target, backup in reversed(moved):
            if backup is not None:
                os.replace(backup, target)
            else:
                target.unlink(missing_ok=True)
        raise
    finally:
        for backup in backups:
            backup.unlink(missing_ok=True)


@contextmanager
def atomic_outputs(*targets):
    """Yield one temporary path per target, in the target's directory (so os.replace is atomic).

    When the block completes, each temporary file is flushed to disk and moved onto its target;
    if the block or a move fails, the temporaries are removed and the targets are left as they
    were."""
    targets = [Path(t) for t in targets]
    temps: list[Path] = []
    try:
        for target in targets:
            fd, name = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
            os.close(fd)
            temps.append(Path(name))
        yield temps
        mode = 0o666 & ~_umask()   # mkstemp makes 0600 files; give the outputs ordinary permissions
        for tmp in temps:
            os.chmod(tmp, mode)
            with open(tmp, "rb+") as f:
                os.fsync(f.fileno())
        _commit(temps, targets)
    finally:
        for tmp in temps:
            tmp.unlink(missing_ok=True)
