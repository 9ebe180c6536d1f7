"""Sim-to-real gap diagnosis (docs/diagnosis.md): where the hold-out misfit lies (channel, maneuver
segment, frequency band), which candidate effects of the effect library explain it (selected
stepwise, each refitted on the training records and judged on the hold-out records only), whether a
gap remains that none of them explains, and how far it shrinks. Never reads .truth.json.

Stages, one module each: channels (what is judged), statistics (cost, blocks, bootstrap, noise
floor, where), candidates (one refit and its judgement; turbulence by the filter-error method of
turbulence.py), stepwise (the selection and the verdict). The HTML page is alexcore.reports.diagnosis.
"""
from .settings import ALL_EFFECTS, CONFIG
from .stepwise import Diagnosis, diagnose

__all__ = ["ALL_EFFECTS", "CONFIG", "Diagnosis", "diagnose"]
