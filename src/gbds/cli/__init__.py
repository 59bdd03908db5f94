"""The ``gbds`` command line: argument parsing only; every command is a thin call into the library."""

from gbds.cli.main import main

__all__ = ["main"]
