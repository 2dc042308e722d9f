"""Backends: one folder per target language, each a printer and a config (templates, context).

  common.py   Jinja2 environment (StrictUndefined, trimmed blocks) over the package data
              `symgen.templates`, the render job, the context every template shares
  c/          C99 printer (double or float), header and source     templates/c/*.jinja
  python/     Python printer, the NumPy module                     templates/python/*.jinja

A new target is a new folder here with a `BACKEND` (see `common.Backend`), its templates
under templates/<name>/, and one line in BACKENDS.

May import: controller, parameters, codegen.collect, codegen.program, the modules of its own package.
"""

from __future__ import annotations

from . import c, python
from .common import Backend, RenderInput

BACKENDS: dict[str, Backend] = {b.name: b for b in (c.BACKEND, python.BACKEND)}


def render(language: str, job: RenderInput) -> dict[str, str]:
    """The files of one backend: file name -> text."""
    return BACKENDS[language].render(job)


__all__ = ["BACKENDS", "Backend", "RenderInput", "render"]
