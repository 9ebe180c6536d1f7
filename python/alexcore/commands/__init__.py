"""Subcommands of the ``alexcore`` command, one module each (see cli.py)."""
