"""The package's data directory and its settings: the TOML files of ``data/``, each read on first
use and then kept, so importing a module reads none of them (``import alexcore`` stays light).

    settings("fitting")["rtol"]        # data/fitting.toml

The dict is shared by every caller: read it, do not change it (a test may monkeypatch an item).
"""
from __future__ import annotations

import functools
from pathlib import Path

from .keys import read_toml

DATA_DIR = Path(__file__).parent / "data"


@functools.lru_cache(maxsize=None)
def settings(name: str) -> dict:
    """data/NAME.toml as a dict; a missing or malformed file raises ValueError naming it."""
    return read_toml(DATA_DIR / f"{name}.toml", ValueError, "settings file")
