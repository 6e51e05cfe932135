"""`python -m rmc` runs the command line."""

from rmc.compiler.cli import entry_point

entry_point()
