"""Code generation: the symbolic model as embeddable C99 and a NumPy module, verified first.

Pipeline (one module per step):
  collect.py       symbolic model → `Kernel`s, each with its CasADi SX function
  casadi_graph.py  SymEngine → CasADi SX (memoised, iterative, whitelisted node types)
  program.py       CasADi's instruction list → `Program`, and the shared `Printer`
  c_backend.py     C printer (double or float)      templates/c/*.jinja
  python_backend.py Python printer                  templates/python/*.jinja
  render.py        Jinja2 (StrictUndefined, trimmed blocks) over templates/
  verify.py        compile, load, compare with the symbolic model and a NumPy step
  generate.py      the whole job, metadata, and the atomic write of the output folder
"""

from .generate import GeneratedCode, GenerateOptions, generate, write_output

__all__ = ["GenerateOptions", "GeneratedCode", "generate", "write_output"]
