"""`python -m symgen.cli`: the console script.

May import: its own package.
"""

from . import entry

entry()
