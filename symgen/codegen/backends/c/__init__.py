"""C99 backend: printer.py (the straight-line code), config.py (templates, context, C API layout).

May import: the modules of its own package.
"""

from .config import BACKEND, STATE_FIELDS, function_layout, state_layout, symbol_clash
from .printer import CPrinter

__all__ = ["BACKEND", "STATE_FIELDS", "CPrinter", "function_layout", "state_layout", "symbol_clash"]
