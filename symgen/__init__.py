"""symgen: symbolic code generation for the extended-Jacobian adaptive operational-space controller.

One function per command-line verb (`symgen.api`): `check`, `params`, `generate`, `simulate`,
`import_urdf`, `import_mjcf`, `tune`; and `load` (alias `load_generated`: the generated C of an output folder),
`load_robot` (a robot file), `derive` (the symbolic model).  The names are imported on first use
(PEP 562), so that `import symgen` and the command line start in milliseconds and a Ctrl-C during
start-up is handled by `symgen.cli`.

May import: api, codegen, description, dynamics, errors, gains.
"""

from __future__ import annotations

import os
from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .api import check, generate, import_mjcf, import_urdf, params, simulate
    from .codegen.cmodule import CModule
    from .description import Robot, load_robot
    from .dynamics.model import Model, derive
    from .errors import RobotFileError
    from .gains import tune

__version__ = "0.1.0"
__all__ = ["Model", "Robot", "RobotFileError", "check", "derive", "generate", "import_mjcf", "import_urdf", "load",
           "load_generated", "load_robot", "params", "simulate", "tune", "__version__"]
_LAZY = {"Robot": ".description", "load_robot": ".description", "RobotFileError": ".errors",
         "Model": ".dynamics.model", "derive": ".dynamics.model", "tune": ".gains",
         **{verb: ".api" for verb in ("check", "params", "generate", "simulate", "import_urdf",
                                         "import_mjcf")}}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(import_module(_LAZY[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'symgen' has no attribute {name!r}")


def load(folder: str | os.PathLike, *, optimisation: str = "-O2") -> CModule:
    """The generated C of an output folder (e.g. "generated/panda") at C speed from Python.

    Compiles the committed C once per user with the system compiler (-O2, the firmware
    warning flags), caches the library by content hash (~/.cache/symgen), and returns an
    object with the functions of the generated NumPy module (m, vm, g, tau, y, ybar, xbar,
    jbar, jbar_dot, kinematics, init, step) taking and returning NumPy arrays.  Refuses a
    folder whose C does not match its <name>.json.  See `symgen.codegen.cmodule`.
    """
    from .codegen.cmodule import load as load_folder

    return load_folder(folder, optimisation=optimisation)


load_generated = load
