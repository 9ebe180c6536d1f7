"""Subcommands of the ``alexcore`` command, one module each (see cli.py), and the argparse types
they share: a bad number is refused by argparse, naming the option, before any work."""
import argparse
import math


def number(text: str, positive: bool = False) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value) or (positive and value <= 0):
        raise argparse.ArgumentTypeError(f"must be a {'positive' if positive else 'finite'} number, got {text!r}")
    return value


def positive_number(text: str) -> float:
    return number(text, positive=True)
