"""What identification shows: residuals and validation per joint, the report JSON, and the plots.

Part of the identification stage.  Plots (matplotlib, the `sim` extra) are drawn into a temporary file
beside the target and renamed over it, as `outfile.write_atomically` writes text.

May import: errors, jsontext, outfile, the modules of its own package.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import HostEnvironmentError, printable
from ..outfile import new_file_mode


def rms_error_per_joint(measured: np.ndarray, predicted: np.ndarray) -> np.ndarray:
    """RMS of (predicted − measured) per joint, relative to the RMS of the measured torque (a fraction)."""
    scale = np.sqrt(np.mean(measured**2, axis=0))
    return np.sqrt(np.mean((predicted - measured) ** 2, axis=0)) / np.maximum(scale, 1e-300)


def save_figure(path: Path, draw: Callable[[Any], None]) -> bool:
    """Draw with ``draw(pyplot)`` and save to ``path`` atomically; False when matplotlib is missing."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    handle, temporary = tempfile.mkstemp(prefix=".symgen-", suffix=".png", dir=path.parent)
    os.fchmod(handle, new_file_mode())
    os.close(handle)
    try:
        draw(plt)
        plt.savefig(temporary, dpi=110)
        os.replace(temporary, path)
    except OSError as exc:
        raise HostEnvironmentError(f"{printable(str(path))}: {exc.strerror or exc}") from None
    finally:
        plt.close("all")
        with contextlib.suppress(FileNotFoundError):
            os.unlink(temporary)
    return True


def trajectory_plot(t: np.ndarray, q: np.ndarray, qd: np.ndarray) -> Callable[[Any], None]:
    def draw(plt: Any) -> None:
        figure, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
        for i in range(q.shape[1]):
            axes[0].plot(t, q[:, i], label=f"q{i + 1}")
            axes[1].plot(t, qd[:, i], label=f"qd{i + 1}")
        axes[0].set_ylabel("q [rad, m]")
        axes[1].set_ylabel("q̇ [rad/s, m/s]")
        axes[1].set_xlabel("t [s]")
        axes[0].legend(ncol=min(q.shape[1], 7), fontsize="small")
        figure.tight_layout()
    return draw


def torque_plot(t: np.ndarray, measured: np.ndarray, predicted: np.ndarray, title: str) -> Callable[[Any], None]:
    def draw(plt: Any) -> None:
        n = measured.shape[1]
        figure, axes = plt.subplots(n, 1, figsize=(8, 1.6 * n + 1), sharex=True, squeeze=False)
        for i in range(n):
            axes[i, 0].plot(t, measured[:, i], lw=0.8, label="measured")
            axes[i, 0].plot(t, predicted[:, i], lw=0.8, label="predicted")
            axes[i, 0].set_ylabel(f"τ{i + 1}")
        axes[0, 0].set_title(title)
        axes[0, 0].legend(fontsize="small")
        axes[-1, 0].set_xlabel("t [s]")
        figure.tight_layout()
    return draw
