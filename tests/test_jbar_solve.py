"""The step's J̄ solve (README, "The J̄ solve"): joint-selection rows read off, the block factorised.

Checked against what symgen did not write: the generated J̄ evaluated by the compiled C at random
configurations (the listed rows are exactly c·e_j, and |det J̄| = |Π c|·|det block| by NumPy), and
`solve_plan` on hand-made symbolic matrices."""

from __future__ import annotations

import ctypes
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import symengine as se
from ccode import FLOAT_STRICT, GENERATED, REPO_ROOT, GeneratedLibrary, committed_library, compile_shared, metadata
from conftest import shipped_robot_paths

from symgen.cli import main
from symgen.codegen.backends.c import CPrinter
from symgen.codegen.backends.c import solve as c_solve
from symgen.codegen.backends.c.solve import UNROLL_MAX_BLOCK, Spelling, unrolled_solve
from symgen.controller import solve_plan

SHIPPED = [p.stem for p in shipped_robot_paths()]
# the 6- and 7-DOF arms' loop builds take 15-30 s each: in the slow tier
BIG = ("panda", "panda_pose", "puma560")
SHIPPED_QUICK = [pytest.param(name, marks=pytest.mark.slow) if name in BIG else name for name in SHIPPED]


@pytest.mark.parametrize("name", SHIPPED)
def test_listed_rows_are_joint_selections_of_the_generated_jbar(name: str, tmp_path: Path):
    c = committed_library(name, tmp_path)
    plan = c.meta["jbar_solve"]
    rows, joints = plan["block_rows"], plan["block_joints"]
    selections = plan["selections"]
    assert len(rows) == len(joints) == c.n - len(selections) >= 1
    assert sorted(rows + [s["row"] for s in selections]) == list(range(c.n))
    assert sorted(joints + [s["joint"] for s in selections]) == list(range(c.n))
    rng = np.random.default_rng(11)
    for _ in range(30):
        (jbar,) = c("Jbar", rng.uniform(-3, 3, c.n))
        jbar = jbar.reshape(c.n, c.n)
        product = 1.0
        for s in selections:
            expected = np.zeros(c.n)
            expected[s["joint"]] = float(Fraction(s["coefficient"]))
            np.testing.assert_array_equal(jbar[s["row"]], expected)
            product *= expected[s["joint"]]
        block = jbar[np.ix_(rows, joints)]
        full, reduced = abs(np.linalg.det(jbar)), abs(product * np.linalg.det(block))
        assert full == pytest.approx(reduced, rel=1e-9, abs=1e-14)


def _matrix(rows: list[list[int]]) -> se.DenseMatrix:
    return se.DenseMatrix([[se.Integer(v) for v in row] for row in rows])


def test_only_exact_unit_rows_are_selections():
    q1, q2 = se.symbols("q1 q2")
    jbar = se.DenseMatrix([[se.cos(q1), se.sin(q2), 1], [0, 0, -2], [0, q1, 0]])
    plan = solve_plan(jbar)
    # row 1 is -2 e_3; row 2's one nonzero entry is not a number, so it stays in the block
    assert [(s.row, s.joint, s.coefficient) for s in plan.selections] == [(1, 2, -2)]
    assert plan.free_rows == (0, 2) and plan.free_joints == (0, 1)


def test_a_joint_is_selected_once_and_a_block_always_remains():
    twice = solve_plan(_matrix([[1, 0], [3, 0]]))  # both rows select joint 1: J̄ is singular
    assert [(s.row, s.joint) for s in twice.selections] == [(0, 0)]
    assert twice.free_rows == (1,) and twice.free_joints == (1,)
    identity = solve_plan(_matrix([[0, 1, 0], [1, 0, 0], [0, 0, 1]]))
    assert len(identity.selections) == 2 and len(identity.free_rows) == 1
    assert {s.joint for s in identity.selections} | set(identity.free_joints) == {0, 1, 2}


# -- the straight-line solve (c/solve.py) against the loops it replaces -------------------------
LOOPS_FIXTURE = Path(__file__).parent / "c" / "jbar_solve_loops.c"
REAL = {"double": (ctypes.c_double, np.float64, "fabs"), "float": (ctypes.c_float, np.float32, "fabsf")}


def random_plan(rng: np.random.Generator, n: int, k: int, literal) -> dict:  # noqa: ANN001
    """A plan as `common.solve_context` gives it: n - k selections (row, joint, 1/c literal), about a
    fifth of the block's entries exact zeros, and exact 0 and ±1 entries in the selected columns."""
    rows, joints = rng.permutation(n), rng.permutation(n)
    coefficients = rng.choice([1.0, -1.0, 2.0, -0.5, 3.0], n - k)
    selections = [(int(r), int(j), literal(1 / c)) for r, j, c in zip(rows[k:], joints[k:], coefficients, strict=True)]
    zeros = [(i, j) for i in range(k) for j in range(k) if rng.random() < 0.2]
    # the block rows' entries in the selected columns: about half exact, 0, 1 and -1 in turn (`outside`)
    exact = [int(r) * n + int(j) for r in rows[:k] for j in joints[k:] if rng.random() < 0.5]
    outside = {offset: (0, 1, -1)[index % 3] for index, offset in enumerate(exact)}
    return {"selections": selections, "free_rows": sorted(int(r) for r in rows[:k]),
            "free_joints": sorted(int(j) for j in joints[:k]), "k": k, "zeros": zeros, "outside": outside}


def table(name: str, ctype: str, values: list) -> str:
    return f"static const {ctype} {name}[{len(values)}] = {{ {', '.join(str(v) for v in values)} }};\n"


def both_solves(plan: dict, n: int, real: str, folder: Path) -> ctypes.CDLL:
    """One library with the fixture's loops and the printed straight-line routines for ``plan``."""
    printer = CPrinter(real)
    k, selections = plan["k"], plan["selections"]
    spelling = Spelling("u", "real", REAL[real][2], printer.literal(1.0), printer.literal(0.0))
    body = unrolled_solve(plan, n, spelling)
    text = [f"#include <math.h>\ntypedef {real} real;\n#define FABS {REAL[real][2]}\n#define ONE {spelling.one}\n",
            f"#define K {k}\n#define N {n}\n#define NSEL {len(selections)}\n"]
    if selections:
        text += [table("block_rows", "int", plan["free_rows"]), table("block_joints", "int", plan["free_joints"]),
                 table("selection_rows", "int", [s[0] for s in selections]),
                 table("selection_joints", "int", [s[1] for s in selections]),
                 table("selection_inverse", "real", [s[2] for s in selections])]
    text.append(f'#include "{LOOPS_FIXTURE}"\n')
    # the straight-line factors have J-bar's layout, in the array J-bar heads (JA: J-bar, LU, the solve's t),
    # and the row pointers for pivots
    signatures = {"factor": "static int u_lu_factor(real JA[3 * N * N], real *pivot[K], real inv_diag[K], real tol)",
                  "solve": "static void u_solve(real LU[2 * N * N], real *const pivot[K], const real inv_diag[K], "
                           "const real Jbar[N * N], const real b[N], real x[N])"}
    for key, signature in signatures.items():
        text.append(signature + " {\n" + "".join(f"    {line}\n" for line in body[key]) + "}\n")
    text.append("int unrolled_factor_solve(real *JA, const real *b, real tol, int *offsets, real *inv_diag,\n"
                "                          real *x) {\n    real *rows[K];\n    int i;\n"
                "    if (!u_lu_factor(JA, rows, inv_diag, tol)) {\n        return 0;\n    }\n"
                "    for (i = 0; i < K; ++i) {\n        offsets[i] = (int)(rows[i] - (JA + N * N));\n    }\n"
                "    u_solve(JA + N * N, rows, inv_diag, JA, b, x);\n    return 1;\n}\n")
    source = folder / "solves.c"
    source.write_text("".join(text))
    extra = (*FLOAT_STRICT, "-Wno-unused-function") if real == "float" else ("-Wno-unused-function",)
    return ctypes.CDLL(str(compile_shared(source, folder / "libsolves.so", "-O2", extra=extra)))


def block_matrices(rng: np.random.Generator, k: int, huge: float) -> list[np.ndarray]:
    """Random, small-integer (ties, exact zeros and singular blocks), near-singular and badly scaled blocks."""
    u, _ = np.linalg.qr(rng.normal(size=(k, k)))
    v, _ = np.linalg.qr(rng.normal(size=(k, k)))
    near = [u @ np.diag(np.r_[np.ones(k - 1), s]) @ v.T for s in (1e-6, 1e-10, 1e-13, 1e-17)]
    return ([rng.normal(size=(k, k)) for _ in range(6)] + [rng.integers(-2, 3, (k, k)).astype(float) for _ in range(8)]
            + near + [rng.normal(size=(k, k)) * huge, rng.normal(size=(k, k)) / huge, np.zeros((k, k))])


def nonfinite_blocks(rng: np.random.Generator, k: int) -> list[np.ndarray]:
    """Blocks with one NaN, +Inf or -Inf, at every entry in turn (random and small-integer blocks around it)."""
    blocks = []
    for index in range(k * k):
        for value in (np.nan, np.inf, -np.inf):
            block = rng.normal(size=(k, k)) if index % 2 else rng.integers(-2, 3, (k, k)).astype(float)
            block.flat[index] = value
            blocks.append(block)
    return blocks


def row_order(ipiv: list[int]) -> list[int]:
    """The block row in each pivot position after the row swaps (i, ipiv[i]) in turn (LAPACK's pivot list)."""
    order = list(range(len(ipiv)))
    for i, other in enumerate(ipiv):
        order[i], order[other] = order[other], order[i]
    return order


def full_jbar(block: np.ndarray, plan: dict, n: int, rng: np.random.Generator) -> np.ndarray:
    """J̄ with the block in its rows and joints (0 at the plan's exact zeros), the plan's exact entries
    in the selected columns, the selection rows c·e_j, the rest random."""
    jbar = rng.normal(size=(n, n))
    block = block.copy()
    for i, j in plan["zeros"]:
        block[i, j] = 0.0
    jbar[np.ix_(plan["free_rows"], plan["free_joints"])] = block
    for offset, value in plan.get("outside", {}).items():
        jbar.flat[offset] = value
    for row, joint, inverse in plan["selections"]:
        jbar[row] = 0.0
        jbar[row, joint] = 1 / float(inverse.rstrip("f"))
    return jbar


@pytest.mark.parametrize("real", ["double", "float"])
@pytest.mark.parametrize(("n", "k"), [(1, 1), (2, 1), (3, 3), (4, 2), (5, 5), (7, 6), (7, 3), (8, 8), (10, 7)])
def test_straight_line_solve_is_bitwise_the_loops(n: int, k: int, real: str, tmp_path: Path):
    """Status, 1/U_kk and x bit for bit equal to the textbook right-looking loops (rows swapped in
    place), and L and U the same numbers in the rows the pivots name, for every block size that is
    printed straight-line, with and without selections and exact zeros, on ties, singular and
    near-singular blocks; a NaN or Inf at any entry of the block is SINGULAR in both."""
    rng = np.random.default_rng(100 * n + k)
    ctype, dtype, _ = REAL[real]
    plan = random_plan(rng, n, k, CPrinter(real).literal)
    lib = both_solves(plan, n, real, tmp_path)
    seen = set()
    blocks = block_matrices(rng, k, 1e150 if real == "double" else 1e30)
    for block in blocks + nonfinite_blocks(rng, k):
        jbar = full_jbar(block, plan, n, rng).astype(dtype)
        b = rng.normal(size=n).astype(dtype)
        for tol in (1e-10, 1e-5, 0.3, 0.9):
            jbar_c, b_c = (ctype * (n * n))(*jbar.ravel()), (ctype * n)(*b)
            lu, inv_diag, x = (ctype * (k * k))(), (ctype * k)(), (ctype * n)()
            ipiv = (ctypes.c_int * k)(*([-1] * k))
            status = lib.loops_factor_solve(jbar_c, b_c, ctype(tol), lu, ipiv, inv_diag, x)
            ja, inv_diag_u, x_u = (ctype * (3 * n * n))(*jbar.ravel()), (ctype * k)(), (ctype * n)()
            offsets = (ctypes.c_int * k)(*([-1] * k))
            status_u = lib.unrolled_factor_solve(ja, b_c, ctype(tol), offsets, inv_diag_u, x_u)
            assert status == status_u, (tol, block)
            assert bytes(ja)[:n * n * dtype().itemsize] == bytes(jbar_c)  # J-bar itself is only read
            if not np.isfinite(jbar[np.ix_(plan["free_rows"], plan["free_joints"])]).all():
                assert status == 0, (tol, block)
            if status:  # (on SINGULAR the factors are left part-way, at a column that can differ)
                assert (bytes(inv_diag), bytes(x)) == (bytes(inv_diag_u), bytes(x_u)), (tol, block)
                # row i of the factors is kept in J-bar's layout, in the storage of block row order[i] (offsets:
                # of the row pointers, in A)
                # (row 0 of U is that row of J-bar as it is: read there, in the first half of JA)
                order = row_order(list(ipiv))
                assert list(offsets) == [plan["free_rows"][row] * n for row in order]
                stored, joints = np.array(ja), plan["free_joints"]
                factors = np.array([[stored[(0 if i == 0 and j > i else n * n) + offsets[i] + joints[j]]
                                     for j in range(k)] for i in range(k)])
                off_diagonal = ~np.eye(k, dtype=bool)
                np.testing.assert_array_equal(factors[off_diagonal], np.array(lu).reshape(k, k)[off_diagonal])
            seen.add(status)
    assert seen == {0, 1}  # both the SINGULAR and the solved path were compared


def test_only_small_blocks_are_printed_straight_line():
    spelling = Spelling("p", "double", "fabs", "1.0", "0.0")
    small = unrolled_solve({"selections": [], "free_rows": list(range(8)), "free_joints": list(range(8)), "k": 8},
                           8, spelling)
    assert small is not None and not any("for (" in line for lines in small.values() for line in lines)
    large = {"selections": [], "free_rows": list(range(9)), "free_joints": list(range(9)), "k": 9}
    assert UNROLL_MAX_BLOCK == 8 and unrolled_solve(large, 9, spelling) is None


# -- the step of every shipped arm: straight-line (generated/) = loops, and = NumPy -------------
@pytest.fixture(scope="module")
def loop_sources(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Each shipped arm generated again with the straight-line solve turned off (UNROLL_MAX_BLOCK = 0):
    the loops every block keeps above the threshold; the C the step had before the straight-line solve."""
    root, built = tmp_path_factory.mktemp("loops"), {}

    def source(name: str) -> Path:
        if name not in built:
            with pytest.MonkeyPatch.context() as patch:
                patch.setattr(c_solve, "UNROLL_MAX_BLOCK", 0)
                assert main(["generate", str(REPO_ROOT / "robots" / f"{name}.yaml"), "-o", str(root / name),
                             "--lang", "c", "-q"]) == 0
            built[name] = root / name / f"{name}.c"
        return built[name]

    return source


def near_singular_configurations(c: GeneratedLibrary, rng: np.random.Generator, count: int) -> list[np.ndarray]:
    """q where det(block of J̄) changes sign along a random segment, found by bisection, and q nudged
    by 1e-14 .. 1e-4 from there: pivots on either side of pivot_tolerance · max|block_ij|."""
    plan = c.meta["jbar_solve"]

    def det(q: np.ndarray) -> float:
        jbar = c("Jbar", q)[0].reshape(c.n, c.n)
        return float(np.linalg.det(jbar[np.ix_(plan["block_rows"], plan["block_joints"])]))

    found = []
    for _ in range(60):
        q0, d = rng.uniform(-3, 3, c.n), rng.normal(size=c.n)
        lo, hi = 0.0, 1.0
        if det(q0 + lo * d) * det(q0 + hi * d) >= 0:
            continue
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if det(q0 + mid * d) * det(q0 + hi * d) < 0 else (lo, mid)
        found += [q0 + (lo + step) * d for step in (0.0, 1e-14, 1e-10, 1e-7, 1e-4)]
        if len(found) >= 5 * count:
            break
    return found


def numpy_step(c: GeneratedLibrary, state, q, qd, xd, xd_dot, xd_ddot) -> tuple[np.ndarray, np.ndarray]:  # noqa: ANN001
    """τ and the next φ̂ of Eqs. (14)-(21) with J̄ solved whole by NumPy (no plan, no block)."""
    n, angle_rows = c.n, c.meta.get("angle_components", [])
    (xbar,) = c("xbar", q)
    jbar, (jdot,) = c("Jbar", q)[0].reshape(n, n), c("Jbar_dot", q, qd)
    jdot = jdot.reshape(n, n)
    alpha, kr, phi = np.array(state.alpha), np.array(state.Kr), np.array(state.phi)
    e = xd - xbar
    e[angle_rows] -= 2 * np.pi * np.ceil((e[angle_rows] - np.pi) / (2 * np.pi))
    qr_d = np.linalg.solve(jbar, xd_dot + alpha * e)
    qr_dd = np.linalg.solve(jbar, xd_ddot - jdot @ qr_d + alpha * (xd_dot - jbar @ qd))
    (ybar,) = c("Ybar", q, qd, qr_d, qr_dd)
    r = qr_d - qd
    tau = ybar @ phi + kr * r + jbar.T @ e
    if state.limit_torque:
        tau = np.clip(tau, -np.array(state.tau_max), np.array(state.tau_max))
    phi_next = phi + state.dt * np.array(state.Gamma) * (ybar.T @ r) if state.adapt else phi
    if state.adapt and state.project_parameters:
        phi_next = np.clip(phi_next, np.array(state.phi_min), np.array(state.phi_max))
    return tau, phi_next


@pytest.mark.parametrize("name", SHIPPED_QUICK)
def test_step_with_the_straight_line_solve_is_bitwise_the_loop_step(name: str, loop_sources, tmp_path: Path):
    """generated/<name>.c (straight-line solve) and the same arm with the loops: status, τ, φ̂ and the
    saturation bits identical on random and near-singular states and with pivot tolerances up to 0.3;
    on the solved states τ and φ̂ also match NumPy's whole-J̄ solve."""
    loops_text = loop_sources(name).read_text()
    straight_text = (GENERATED / name / f"{name}.c").read_text()
    assert f"for (col = 0; col < {metadata(name)['jbar_solve']['block_rows'].__len__()}; ++col)" in loops_text
    assert "for (col = 0;" not in straight_text and f"{name}_block_rows" not in straight_text
    libs = [GeneratedLibrary(compile_shared(source, tmp_path / f"lib{tag}.so", "-O2"), metadata(name))
            for tag, source in (("straight", GENERATED / name / f"{name}.c"), ("loops", loop_sources(name)))]
    c = libs[0]
    rng = np.random.default_rng(sum(map(ord, name)))
    configurations = [rng.uniform(-3, 3, c.n) for _ in range(40)] + near_singular_configurations(c, rng, 8)
    statuses, checked = [], 0
    for index, q in enumerate(configurations):
        qd, xd_dot, xd_ddot = rng.uniform(-1, 1, (3, c.n))
        xd = c("xbar", q)[0] + rng.uniform(-0.05, 0.05, c.n)
        tolerance = (None, 1e-3, 0.3)[index % 3]
        phi_start = np.array(c.init().phi) * rng.uniform(0.5, 1.5, c.p)
        outcomes = []
        for lib in libs:
            state = lib.init()
            if tolerance is not None:
                state.pivot_tolerance = tolerance
            state.phi[:] = list(phi_start)
            status, tau = lib.step(state, q, qd, xd, xd_dot, xd_ddot)
            outcomes.append((status, tau.tobytes(), np.array(state.phi).tobytes(), state.saturated))
        assert outcomes[0] == outcomes[1], f"{name}: state {index}"
        statuses.append(outcomes[0][0])
        jbar = c("Jbar", q)[0].reshape(c.n, c.n)
        if outcomes[0][0] == 0 and np.linalg.cond(jbar) < 1e6:
            reference_state = c.init()
            reference_state.phi[:] = list(phi_start)
            tau_ref, phi_ref = numpy_step(c, reference_state, q, qd, xd, xd_dot, xd_ddot)
            # each to its own scale: φ̂ (planar3_drive: 1.7e6) is rounded as φ̂, not as τ
            for got, ref in ((outcomes[0][1], tau_ref), (outcomes[0][2], phi_ref)):
                tolerance_abs = 1e-12 * np.linalg.cond(jbar) * (1 + np.abs(ref).max())
                np.testing.assert_allclose(np.frombuffer(got), ref, rtol=0, atol=tolerance_abs)
            checked += 1
    assert statuses.count(0) >= 20 and statuses.count(1) >= 3, statuses  # both OK and SINGULAR compared
    assert checked >= 20
