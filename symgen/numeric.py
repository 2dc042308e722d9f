"""Fast numeric evaluation of SymEngine matrices (common subexpressions shared)."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import symengine as se


def lambdify(args: Sequence[se.Symbol], matrix: se.DenseMatrix) -> Callable[..., np.ndarray]:
    """f(*arrays) -> ndarray of the matrix's shape; the arrays are concatenated into ``args``."""
    lam = se.Lambdify(list(args), matrix, cse=True, backend="lambda")
    shape = (matrix.rows, matrix.cols)

    def evaluate(*arrays: np.ndarray) -> np.ndarray:
        flat = np.concatenate([np.ravel(np.asarray(a, dtype=float)) for a in arrays])
        return np.asarray(lam(flat), dtype=float).reshape(shape)

    return evaluate


def random_configurations(joint_types: Sequence[str], count: int, rng: np.random.Generator) -> np.ndarray:
    """Random joint positions: revolute uniform in [−π, π], prismatic uniform in [−0.5, 0.5] m."""
    q = rng.uniform(-np.pi, np.pi, size=(count, len(joint_types)))
    for i, kind in enumerate(joint_types):
        if kind == "prismatic":
            q[:, i] = rng.uniform(-0.5, 0.5, size=count)
    return q
