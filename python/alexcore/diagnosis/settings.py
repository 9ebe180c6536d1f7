"""The diagnosis settings (data/diagnosis.toml)."""
from __future__ import annotations

from ..effects import LIBRARY
from ..config import settings

CONFIG = settings("diagnosis")
# The candidates are the registry's effects (data/effects.toml), in the order their bootstrap
# seeds were drawn; diagnosis.toml holds only how each is fitted.
ALL_EFFECTS = list(CONFIG["candidates"])
if set(ALL_EFFECTS) != set(LIBRARY):
    raise ValueError(f"data/diagnosis.toml: [candidates] must be the effects of data/effects.toml "
                     f"(missing: {', '.join(sorted(set(LIBRARY) - set(ALL_EFFECTS))) or 'none'}; "
                     f"unknown: {', '.join(sorted(set(ALL_EFFECTS) - set(LIBRARY))) or 'none'})")
