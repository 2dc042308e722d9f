"""`symgen simulate`: the generated controller in closed loop with an independent plant.

The last stage of the flow; may import every earlier one.  One module per job: :mod:`.spec` (x̄_d(t)
and its derivatives from the typed `simulation:` section), :mod:`.controllers` (the generated C or
Python behind one module-like face, and where the code comes from), :mod:`.reuse` (the checks code
passes before it is compiled or imported, and the reuse rule: the controller digest), :mod:`.loop` (the closed loop
against :mod:`symgen.plant`), :mod:`.analysis` (summary, Lyapunov V of Eq. 25), :mod:`.plots` (the
files of a run) and :mod:`.cli` (`symgen simulate`).
"""

from __future__ import annotations

from .analysis import VERDICTS, Lyapunov, Verdict, judge, lyapunov, print_summary, summarize
from .cli import cmd_simulate, register
from .controllers import cache_entry, generated_folder, load_controller, open_controller
from .loop import DivergenceError, SimulationResult, simulate
from .plots import plot, write_outputs
from .spec import DesiredTrajectory, SimulationSpec, desired_samples, simulation_spec, task_values

__all__ = [
    "VERDICTS", "DesiredTrajectory", "DivergenceError", "Lyapunov", "SimulationResult", "SimulationSpec", "Verdict",
    "cache_entry", "cmd_simulate", "desired_samples", "generated_folder", "judge", "load_controller", "lyapunov",
    "open_controller", "plot", "print_summary", "register", "simulate", "simulation_spec", "summarize", "task_values",
    "write_outputs",
]
