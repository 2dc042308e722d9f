"""`python -m symgen`: the same command line as the `symgen` script.

May import: cli.
"""

from .cli import entry

entry()
