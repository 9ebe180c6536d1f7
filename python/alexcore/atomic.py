"""Output files: checked before the work (prepare_output), written whole or not at all (atomic_outputs:
temporary files beside the targets, then os.replace)."""
from __future__ import annotations

import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path

from .keys import check_name


class OutputError(ValueError):
    """An output destination that cannot be written; the message names it."""


def prepare_output(dest, directory: bool = False) -> Path:
    """Check an output destination before the work that fills it starts, so that a bad one fails
    at once rather than after a long computation; returns it as a Path.

    ``directory``: dest is a directory to write into, else a file to write. Missing directories
    (dest, or the file's) are created. OutputError names dest when it is empty, names a file where
    a directory is wanted or a directory where a file is, or lies in a directory that cannot be
    written."""
    text = check_name(dest, "output", OutputError)
    path = Path(text)
    if not directory and (text.endswith(os.sep) or path.name in ("", ".", "..")):
        raise OutputError(f"output '{text}': names a directory, but a file name is wanted")
    if path.is_dir() != directory and path.exists():
        want, got = ("a directory", "a file") if directory else ("a file", "a directory")
        raise OutputError(f"output '{text}': is {got}, but {want} is wanted")
    folder = path if directory else path.parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):   # the surest test of writability (root ignores modes)
            pass
    except (FileExistsError, NotADirectoryError):
        raise OutputError(f"output '{text}': '{_existing_file(folder)}' is a file, not a directory") from None
    except OSError as e:
        raise OutputError(f"output '{text}': cannot write in '{folder}': {e.strerror}") from None
    return path


def _existing_file(folder: Path) -> Path:
    """The first component of folder that exists as a non-directory."""
    for p in [*reversed(folder.parents), folder]:
        if p.exists() and not p.is_dir():
            return p
    return folder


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
