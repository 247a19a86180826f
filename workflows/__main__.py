"""``python -m workflows``: the same command line as ``python -m harness``."""

from .cli import console

console()
