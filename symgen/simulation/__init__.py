"""`symgen simulate`: the generated controller in closed loop with an independent plant.

The last stage of the flow; may import every earlier one.  One module per job: :mod:`.spec` (x̄_d(t)
and its derivatives from the typed `simulation:` section), :mod:`.controllers` (the generated C or
Python behind one module-like face, and where the code comes from), :mod:`.reuse` (the checks code
passes before it is compiled or imported, and the reuse rule: the controller digest), :mod:`.loop` (the closed loop
against :mod:`symgen.plant`), :mod:`.analysis` (summary, Lyapunov V of Eq. 25), :mod:`.plots` (the
files of a run) and :mod:`.cli` (`symgen simulate`).
"""

from __future__ import annotations

__all__ = [
    "VERDICTS", "DesiredTrajectory", "DivergenceError", "Lyapunov", "SimulationResult", "SimulationSpec", "Verdict",
    "cache_entry", "cmd_simulate", "desired_samples", "generated_folder", "judge", "load_controller", "lyapunov",
    "open_controller", "plot", "print_summary", "register", "simulate", "simulation_spec", "summarize", "task_values",
    "write_outputs",
]


def __getattr__(name: str) -> object:
    """The names of ``__all__``, each from its module on first use: `symgen --help`, a bad robot file
    and every other command stay quick (the closed loop's modules import SymPy, CasADi, Pinocchio);
    `symgen.cli` reaches `simulate`'s options through :mod:`.cli` alone."""
    if name not in __all__:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    from . import analysis, cli, controllers, loop, plots, spec

    value = next(getattr(m, name) for m in (analysis, cli, controllers, loop, plots, spec) if hasattr(m, name))
    globals()[name] = value
    return value
