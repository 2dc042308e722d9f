"""The files of a run: summary.json, timeseries.npz and the figures of the paper as PNGs.

Part of the simulation stage (the last of the flow); imports NumPy, matplotlib (only when plotting,
an optional dependency), :mod:`symgen.errors`, the write protocol of :mod:`symgen.output`
and the siblings :mod:`.loop` (for the result type), :mod:`.spec` and :mod:`.analysis` (each row of x̄
labelled by its expression, errors in mm for positions and mrad for angles).

The output folder is written like `symgen generate`'s (issue 16, item 3): checked before the run
(`check_out_folder`), then every file replaced atomically under a lock; the files symgen wrote are
listed, with their SHA-256, in the manifest ``symgen-simulation.json``, and only those are ever
replaced or removed (the plots of an earlier run that this run does not make are removed, a
user's file beside them is not). A folder holding other files and no manifest is refused.

May import: errors, jsontext, output, the modules of its own package.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__, jsontext
from ..errors import HostEnvironmentError, printable
from ..output import IGNORED_WHEN_EMPTY, JOURNAL, STAGING, OutputFolderError, check_output, replace_output
from .analysis import SCALE
from .loop import SimulationResult
from .spec import UNITS, row_kinds, row_labels

MANIFEST_STEM = "symgen-simulation"  # the manifest is <stem>.json, in the format of generate's <robot>.json
MANIFEST = MANIFEST_STEM + ".json"


def _manifest(folder: Path) -> bool:
    """Whether ``folder`` holds symgen's simulation manifest (a regular file naming itself)."""
    path = folder / MANIFEST
    try:
        data = json.loads(path.read_bytes()) if path.is_file() and not path.is_symlink() else None
    except (OSError, ValueError):
        return False
    return (isinstance(data, dict) and str(data.get("generator", "")).startswith("symgen")
            and data.get("robot") == MANIFEST_STEM)


def check_out_folder(out: str | Path) -> None:
    """Refuse, before anything runs, an output folder the run could not write or must not touch:
    `OutputFolderError` (bad input: not a folder, or files symgen did not write and no manifest),
    `HostEnvironmentError` (not writable). Writes nothing."""
    folder = Path(out)
    where = printable(str(folder))
    if os.path.lexists(folder) and not folder.is_dir():
        raise OutputFolderError(f"{where}: exists and is not a folder; choose another --out")
    existing = folder
    while not os.path.lexists(existing) and existing != existing.parent:
        existing = existing.parent
    if not os.path.isdir(existing):
        raise HostEnvironmentError(f"{where}: cannot write the simulation there: {printable(str(existing))} is not "
                                   f"a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        what = "the output folder" if existing == folder else f"{printable(str(existing))}, where it would be created,"
        raise HostEnvironmentError(f"{where}: cannot write the simulation there: {what} is not writable")
    if existing != folder:
        return
    others = [n for n in os.listdir(folder) if n not in IGNORED_WHEN_EMPTY and n != JOURNAL
              and not STAGING.fullmatch(n)]
    if others and not _manifest(folder):
        raise OutputFolderError(f"{where}: refusing to write the simulation there: it holds {len(others)} "
                                f"file{'s' if len(others) > 1 else ''} and no {MANIFEST} (symgen's list of the "
                                f"files of an earlier run); choose an empty or new folder")
    check_output(folder, MANIFEST_STEM, ())


def write_outputs(result: SimulationResult, summary: dict, series: dict[str, np.ndarray], out: str | Path,
                  plots: bool = True) -> list[Path]:
    """summary.json, timeseries.npz and (optionally) the PNG plots into ``out``, replacing only
    the files of symgen's earlier simulation there (see the module's docstring)."""
    out = Path(out)
    check_out_folder(out)
    files: dict[str, bytes] = {"summary.json": (jsontext.dumps(summary, indent=2) + "\n").encode()}
    buffer = io.BytesIO()
    np.savez_compressed(
        buffer, t=result.t, q=result.q, qd=result.qd, phi_hat=result.phi, tau=result.tau,
        status=result.status, saturated=result.saturated, xbar_d=result.xbar_d, xbar_d_dot=result.xbar_d_dot,
        xbar=series["xbar"], e=series["e"], r=series["r"], V=series["V"], parameter_names=np.array(result.names),
    )
    files["timeseries.npz"] = buffer.getvalue()
    if plots:
        files.update(plot(result, summary, series))
    manifest = {"generator": f"symgen {__version__} simulate", "robot": MANIFEST_STEM, "arm": result.robot.name,
                "controller": result.controller,
                "files": {name: hashlib.sha256(data).hexdigest() for name, data in sorted(files.items())}}
    files[MANIFEST] = (jsontext.dumps(manifest, indent=2) + "\n").encode()
    replace_output(out, files, MANIFEST_STEM)
    return [out / name for name in files]


PLOT_LIMIT = 1e100  # |values| drawn at most this far out: matplotlib's ticker overflows on a range near 1e308


def _shown(values: Any) -> np.ndarray:
    """``values`` as drawn: clipped to ±PLOT_LIMIT (inf at the edge, NaN left out), so that a run with a
    1e308 reference or an overflowing V is still plotted instead of ending in matplotlib's OverflowError."""
    with np.errstate(invalid="ignore"):
        return np.clip(np.asarray(values, dtype=float), -PLOT_LIMIT, PLOT_LIMIT)


def _short(label: str, width: int = 24) -> str:
    """An axis label: the row's expression, cut to ``width`` characters."""
    return label if len(label) <= width else label[:width - 1] + "…"


def plot(result: SimulationResult, summary: dict, series: dict[str, np.ndarray]) -> dict[str, bytes]:
    """The figures of the paper (Figs. 3–7, 9–14) plus the Lyapunov function: file name -> PNG bytes."""
    robot, m, n = result.robot, result.robot.m, result.robot.n
    figures = _Figures(_pyplot(), f"{robot.name}: {result.controller} controller, {summary.get('verdict', '?')}")
    rows = _Rows(row_labels(robot), row_kinds(robot))  # each row by its expression, in its own unit
    _plot_task_errors(figures, result, series, rows)  # Figs. 3, 9
    _plot_desired_and_actual(figures, result, series, rows, range(m), "task_path.png",  # Figs. 4, 10
                             "desired and actual task trajectories")
    if m == 2:  # the path in the plane
        _plot_task_plane(figures, result, series, rows)
    _plot_torques(figures, result)  # Figs. 5, 11
    if n > m:  # Figs. 6, 12
        _plot_desired_and_actual(figures, result, series, rows, range(m, n), "subtasks.png", "subtask functions")
    _plot_joints(figures, result)  # Fig. 13
    _plot_parameters(figures, result, summary)  # Figs. 7, 14
    _plot_lyapunov(figures, result, series)  # Eq. (25)
    return figures.files


def _pyplot() -> Any:
    """matplotlib.pyplot on the Agg backend (no display); matplotlib is an optional dependency."""
    try:
        import matplotlib
    except ImportError:
        raise HostEnvironmentError("plots need matplotlib (pip install 'symgen[sim]'), or use --no-plots") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


class _Figures:
    """The PNGs of a run as they are drawn: each figure titled with the run, saved as bytes and closed."""

    def __init__(self, plt: Any, title: str) -> None:
        self.plt, self.title = plt, title
        self.files: dict[str, bytes] = {}

    def stacked(self, rows: int, height: float = 1.8) -> tuple[Any, Any]:
        """A figure of ``rows`` panels over a shared time axis, and the panels."""
        fig, axes = self.plt.subplots(rows, 1, sharex=True, figsize=(6.4, 0.6 + height * rows), squeeze=False)
        for ax in axes[:, 0]:
            ax.grid(True, alpha=0.4)
        axes[-1, 0].set_xlabel("time [s]")
        return fig, axes[:, 0]

    def save(self, fig: Any, name: str, heading: str) -> None:
        """``fig`` as the PNG file ``name``, headed by the run's title and ``heading``."""
        fig.suptitle(f"{self.title}: {heading}", fontsize=10)
        fig.tight_layout()
        png = io.BytesIO()
        fig.savefig(png, format="png", dpi=90)
        self.plt.close(fig)
        self.files[name] = png.getvalue()


@dataclass(frozen=True)
class _Rows:
    """The rows of x̄ as the axes name them: each row's expression and its kind (position, angle, ...)."""

    labels: list[str]
    kinds: list[str]

    def axis_label(self, i: int) -> str:
        return f"{_short(self.labels[i])} [{UNITS[self.kinds[i]]}]"


def _plot_task_errors(figures: _Figures, result: SimulationResult, series: dict[str, np.ndarray], rows: _Rows) -> None:
    """task_errors.png: e(t) of each task row, in mm or mrad."""
    fig, axes = figures.stacked(result.robot.m)
    for i, ax in enumerate(axes):
        scale, unit = SCALE[rows.kinds[i]]
        ax.plot(result.t, _shown(scale * series["error"][:, i]), lw=1)
        ax.set_ylabel(f"e({_short(rows.labels[i])}) [{unit}]")
    figures.save(fig, "task_errors.png", "operational space tracking errors e(t)")


def _plot_desired_and_actual(figures: _Figures, result: SimulationResult, series: dict[str, np.ndarray],
                             rows: _Rows, which: range, name: str, heading: str) -> None:
    """The rows ``which`` of x̄_d(t) (dashed) and of x̄(t) from the plant: the task's or the subtasks'."""
    fig, axes = figures.stacked(len(which))
    for i, ax in zip(which, axes, strict=True):
        ax.plot(result.t, _shown(result.xbar_d[:, i]), "--", lw=1.2, label="desired")
        ax.plot(result.t, _shown(series["xbar"][:, i]), lw=1, label="actual")
        ax.set_ylabel(rows.axis_label(i))
    axes[0].legend(loc="best", fontsize=8)
    figures.save(fig, name, heading)


def _plot_task_plane(figures: _Figures, result: SimulationResult, series: dict[str, np.ndarray], rows: _Rows) -> None:
    """task_plane.png: a two-row task's desired and actual path in its plane."""
    fig, ax = figures.plt.subplots(figsize=(5, 5))
    ax.plot(_shown(result.xbar_d[:, 0]), _shown(result.xbar_d[:, 1]), "--", label="desired")
    ax.plot(_shown(series["xbar"][:, 0]), _shown(series["xbar"][:, 1]), lw=1, label="actual")
    ax.plot(*_shown(series["xbar"][0, :2]), "o", label="start")
    ax.set_xlabel(rows.axis_label(0))
    ax.set_ylabel(rows.axis_label(1))
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.4)
    ax.legend(fontsize=8)
    figures.save(fig, "task_plane.png", "path in the plane")


def _plot_torques(figures: _Figures, result: SimulationResult) -> None:
    """torques.png: τ on each controller period, with the torque limits where there are any."""
    fig, axes = figures.stacked(result.robot.n)
    for i, ax in enumerate(axes):
        ax.plot(result.t[:-1], _shown(result.tau[:, i]), lw=1)
        if np.isfinite(result.torque_limit[i]):
            for sign in (1, -1):
                ax.axhline(float(_shown(sign * result.torque_limit[i])), color="r", lw=0.8, ls=":")
        ax.set_ylabel(f"tau_{i + 1} [N m]")
    figures.save(fig, "torques.png", "control input torques")


def _plot_joints(figures: _Figures, result: SimulationResult) -> None:
    """joints.png: q(t)."""
    fig, axes = figures.stacked(result.robot.n)
    for i, ax in enumerate(axes):
        ax.plot(result.t, _shown(result.q[:, i]), lw=1)
        ax.set_ylabel(f"q{i + 1} [rad]")
    figures.save(fig, "joints.png", "joint positions")


def _plot_parameters(figures: _Figures, result: SimulationResult, summary: dict) -> None:
    """parameters.png: φ̂(t) of the adapted parameters."""
    fig, axes = figures.stacked(1, 3.6)
    for j, name in enumerate(result.names):
        if name in summary["adapted"]:
            axes[0].plot(result.t, _shown(result.phi[:, j]), lw=1, label=name)
    axes[0].set_ylabel("phi-hat")
    if summary["adapted"]:  # no estimate adapted (adapt: false, all known): no legend, and no UserWarning line
        axes[0].legend(loc="best", fontsize=7, ncol=2)
    else:
        axes[0].text(0.5, 0.5, "no parameter adapted", ha="center", va="center", transform=axes[0].transAxes)
    figures.save(fig, "parameters.png", "parameter estimates")


def _plot_lyapunov(figures: _Figures, result: SimulationResult, series: dict[str, np.ndarray]) -> None:
    """lyapunov.png: V(t) of Eq. (25), on a log scale."""
    fig, axes = figures.stacked(1, 3.0)
    axes[0].semilogy(result.t, _shown(np.maximum(series["V"], 1e-300)), lw=1)
    axes[0].set_ylabel("V (Eq. 25)")
    figures.save(fig, "lyapunov.png", "Lyapunov function V")
