"""The diagnosis settings (data/diagnosis.toml)."""
from __future__ import annotations

from ..config import settings
from ..mechanics.effects import registry

CONFIG = settings("diagnosis")
# The candidates are effects of the registry (data/effects.toml), in the order their bootstrap
# seeds are drawn; diagnosis.toml holds only how each is fitted.
ALL_EFFECTS = list(CONFIG["candidates"])
if unknown := [name for name in ALL_EFFECTS if name not in registry()]:
    raise ValueError(f"data/diagnosis.toml: [candidates.{unknown[0]}] is not an effect of data/effects.toml "
                     f"(known: {', '.join(registry())})")
