"""The diagnosis settings (data/diagnosis.toml), read once."""
from __future__ import annotations

import tomllib

from ..model import DATA_DIR

CONFIG = tomllib.loads((DATA_DIR / "diagnosis.toml").read_text())
ALL_EFFECTS = list(CONFIG["candidates"])
