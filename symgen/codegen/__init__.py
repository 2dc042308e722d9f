"""Code generation: the symbolic model as embeddable C99 and a NumPy module, verified first.

Pipeline (one module per step):
  collect.py       symbolic model → `Kernel`s, each with its CasADi SX function
  casadi_graph.py  SymEngine → CasADi SX (memoised, iterative, whitelisted node types)
  program.py       CasADi's instruction list → `Program`, and the shared `Printer`
  backends/        one folder per target (c/, python/): printer + config; common.py: Jinja2
                   (StrictUndefined, trimmed blocks) over the package data symgen.templates
  compile.py       compile the C (verification's split build, the library `symgen.load` caches)
  cmodule.py       the C through ctypes from the json's layout (`CModule`); `symgen.load`
  cache.py         the per-user cache of compiled libraries; reading an output folder
  cache_prune.py   the cache kept bounded (least recently used entries first)
  verify.py        compare with the symbolic model and a NumPy step (C through cmodule.py)
  generate.py      the whole job, metadata, and the atomic write of the output folder

May import: the modules of its own package.
"""

from .generate import GeneratedCode, GenerateOptions, generate, write_output

__all__ = ["GenerateOptions", "GeneratedCode", "generate", "write_output"]
