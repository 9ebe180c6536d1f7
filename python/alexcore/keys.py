"""The checks of what users write: the keys of their tables (model files, maneuver cards, mapping
files, record JSON) and their file names. A key the reader does not know is named, with its file
and table and the closest known key, so a typo is never read as a different input; an empty file
name is refused rather than read as the working directory or as an absent option."""
from __future__ import annotations

import difflib
import os
import tomllib
from pathlib import Path


def closest(key, known) -> str | None:
    """The known key nearest to ``key`` (difflib), or None when none is near."""
    hits = difflib.get_close_matches(str(key), [str(k) for k in known], n=1, cutoff=0.6)
    return hits[0] if hits else None


def unknown_keys(table: dict, known) -> list[str]:
    """One phrase per key of ``table`` not in ``known``: "'axsi' (did you mean 'axis'?)"."""
    known = list(known)
    out = []
    for key in table:
        if key not in known:
            near = closest(key, known)
            out.append(f"'{key}'" + (f" (did you mean '{near}'?)" if near else ""))
    return out


def check_keys(table: dict, known, where: str, error: type[Exception] = ValueError) -> None:
    """Raise ``error`` naming ``where`` (file and table) and each key of ``table`` not in ``known``."""
    unknown = unknown_keys(table, known)
    if unknown:
        raise error(f"{where}: unknown key{'s' if len(unknown) > 1 else ''} {', '.join(unknown)} "
                    f"(known: {', '.join(map(str, known))})")


def check_table(value, where: str, error: type[Exception] = ValueError) -> dict:
    """``value`` if it is a table (dict), else ``error`` naming ``where``."""
    if not isinstance(value, dict):
        raise error(f"{where}: must be a table, got {value!r}")
    return value


def check_name(path, what: str, error: type[Exception] = ValueError) -> str:
    """The text of a file name users give (``what``: "output", "model file" ...); ``error`` when it
    is empty (Path('') would be '.', the working directory) or holds a NUL."""
    text = os.fspath(path)
    if not text.strip():
        raise error(f"{what} {text!r}: empty name")
    if "\0" in text:
        raise error(f"{what} {text!r}: a NUL character cannot be in a file name")
    return text


def read_toml(path, error: type[Exception], what: str) -> dict:
    """A TOML file users write, as a dict; ``error`` names the file when it is missing, not UTF-8
    or not valid TOML."""
    check_name(path, what, error)
    try:
        return tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise error(f"{path}: no such {what}") from None
    except IsADirectoryError:
        raise error(f"{path}: is a directory, not a {what}") from None
    except UnicodeDecodeError as e:
        raise error(f"{path}: not a UTF-8 text file (byte {e.start}: {e.reason})") from None
    except tomllib.TOMLDecodeError as e:
        raise error(f"{path}: not valid TOML: {e}") from None
