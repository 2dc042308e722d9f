"""The Lagrangian dynamics evaluated numerically: M, ∂M/∂q, the Christoffel Vm, G, F_d q̇ and
the regressor columns of every standard parameter (with the drive train: armature I_a on M's
diagonal, Coulomb F_c sgn(q̇)), from compiled link Jacobians.

The dynamics stage, beside `lagrange` (the same energies, symbolically).  The kinetic
energy of link i in its own frame is T_i = ½(m|v|² + 2ω·(h × v) + ωᵀI_oω) with v = J_v,i q̇ and
ω = J_ω,i q̇ (`lagrange.link_jacobians`), so M(q) = Σ_i [m J_vᵀJ_v + J_ωᵀS(h)J_v + (J_ωᵀS(h)J_v)ᵀ
+ J_ωᵀ I_o J_ω] is linear in the standard parameters.  Only the link Jacobians and their
derivatives ∂J/∂q_k are symbolic (small, compiled once); M, its derivatives and the Christoffel
symbols Vm_kj = ½ Σ_i (∂M_kj/∂q_i + ∂M_ki/∂q_j − ∂M_ij/∂q_k) q̇_i (Property 2) are formed
numerically, for one state or N stacked ones at once: at given parameters (`EnergyModel.dynamics`)
through each link's spatial inertia B = Σ_p φ_p B_p, M = Σ_i J_iᵀ B_i J_i; the regressor's columns
(`EnergyModel.regressor`) write M^(p) = Jᵀ B_p J with J = [J_v; J_ω] and B_p the parameter's basis of
the spatial inertia, and contract ∂J/∂q with q̇ and q̇_r before any product, so they never form the
n × n × n ∂M/∂q.  This is what verification compares the generated code with: an energy (Lagrange)
formulation, independent of the Newton–Euler recursion that the code prints, that costs O(n³) numbers
per state and no expanded symbolic form, so it scales to
hyper-redundant arms.  G = ∂U/∂q, U = −Σ gᵀ(m o_i + R_i h_i): ∂o_i/∂q_k = R_i J_v,i[:, k] and
∂R_i/∂q_k = S(R_i J_ω,i[:, k]) R_i give G_k = −Σ_i g_iᵀ(m J_v,i[:, k] + J_ω,i[:, k] × h_i) with
g_i = R_iᵀ g.

May import: description, kinematics, numeric, the modules of its own package.
"""

from __future__ import annotations

import numpy as np
import symengine as se

from ..description import Robot
from ..kinematics import Frames
from ..numeric import lambdify_many
from .lagrange import PARAMETER_KINDS, joint_parameter_values, link_jacobians

# Per link, the index in PARAMETER_KINDS of the first moments and of the inertia entries.
FIRST_MOMENTS = (1, 2, 3)  # MX, MY, MZ
INERTIA_ENTRIES = {4: (0, 0), 5: (0, 1), 6: (0, 2), 7: (1, 1), 8: (1, 2), 9: (2, 2)}  # XX XY XZ YY YZ ZZ


class EnergyModel:
    """The Lagrangian dynamics of ``robot`` as numbers, linear in the standard parameters.

    Every method takes one state (arrays of n) or N states stacked (N × n arrays, one row a state):
    the link Jacobians of all N come from one call of the compiled function and every product
    below runs over the leading state axis (verification evaluates 50 states per check at once)."""

    def __init__(self, robot: Robot, q: list[se.Symbol], local: list, frames: Frames) -> None:
        self.robot, self.n = robot, robot.n
        n = robot.n
        matrices = []
        for i in range(n):
            jv, jw = link_jacobians(robot, local, i)
            jacobian = se.DenseMatrix(6, n, [*(jv[r, c] for r in range(3) for c in range(n)),
                                             *(jw[r, c] for r in range(3) for c in range(n))])
            derivative = se.DenseMatrix(6 * n, n, [se.diff(jacobian[r, c], q[k])
                                                   for k in range(n) for r in range(6) for c in range(n)])
            gravity = frames.rotations[i].T * se.DenseMatrix(list(robot.gravity))  # g in frame i
            matrices += [jacobian, derivative, gravity]
        self._evaluate = lambdify_many(q, matrices)
        self._joint_kind: list[tuple[str, int] | None] = []
        for i, link in enumerate(robot.links):
            self._joint_kind += [None] * len(PARAMETER_KINDS)
            self._joint_kind += [(kind, i) for kind, value in joint_parameter_values(link) if value is not None]
        self._link_rows = [k for k, joint in enumerate(self._joint_kind) if joint is None]

    def _links(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """At N states (N × n): J = [J_v; J_ω] (N × links × 6 × n), ∂J/∂q_k (N × links × n × 6 × n,
        [.., k] = ∂J/∂q_k) and g in each link's frame (N × links × 3), from one batched call."""
        n = self.n
        values = self._evaluate.batch(q).reshape(len(q), n, 6 * n + 6 * n * n + 3)  # per link: J, ∂J, g
        jacobian = values[..., :6 * n].reshape(len(q), n, 6, n)
        d_jacobian = values[..., 6 * n:6 * n + 6 * n * n].reshape(len(q), n, n, 6, n)
        return jacobian, d_jacobian, values[..., -3:]

    def regressor(self, q: np.ndarray, qd: np.ndarray, qr_d: np.ndarray, qr_dd: np.ndarray) -> dict[str, np.ndarray]:
        """The columns of Ȳ_std (Eq. 19) by parts, each (n, N_std) (N × n × N_std for N stacked states):
        "inertial" ∂(M q̈_r)/∂φ, "coriolis" ∂(Vm q̇_r)/∂φ with the Christoffel Vm, "static" ∂(G + F_d q̇)/∂φ.

        Per link, M^(p) = Jᵀ B_p J with J = [J_v; J_ω] and B_p the parameter's 6 × 6 basis of the spatial
        inertia (`_INERTIA_BASIS`), so Vm q̇_r = ½ Σ_ij (∂_i M_kj + ∂_j M_ki − ∂_k M_ij) q̇_i q̇_r,j is
        formed from ∂J/∂q contracted with q̇ and q̇_r first, never from the n × n × n ∂M/∂q:
        O(n²) numbers per parameter instead of O(n³)."""
        single = np.ndim(q) == 1
        q, qd, qr_d, qr_dd = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (q, qd, qr_d, qr_dd))
        n, states = self.n, len(q)
        jacobian, d_jacobian, g = self._links(q)
        inertial = _inertia_products(jacobian, _apply(jacobian, qr_dd))
        coriolis = _christoffel_products(jacobian, d_jacobian, qd, qr_d)
        static = _link_gravity(jacobian[..., :3, :], jacobian[..., 3:, :], g)
        kinds = self._joint_kind  # per standard parameter: None (a link's ten, link by link) or (kind, joint)
        out = {name: np.zeros((states, len(kinds), n)) for name in ("inertial", "coriolis", "static")}
        for name, of_links in (("inertial", inertial), ("coriolis", coriolis), ("static", static)):
            out[name][:, self._link_rows] = of_links.reshape(states, -1, n)
        for k, joint in enumerate(kinds):  # F_v q̇_r, F_c sgn(q̇_r) (sgn(0) = 0), I_a q̈_r,i
            if joint is not None:
                kind, i = joint
                part, value = {"IA": ("inertial", qr_dd[:, i]), "FV": ("static", qr_d[:, i]),
                               "FC": ("static", np.sign(qr_d[:, i]))}[kind]
                out[part][:, k, i] = value
        return {name: (rows[0] if single else rows).swapaxes(-1, -2) for name, rows in out.items()}

    def dynamics(self, name: str, q: np.ndarray, qd: np.ndarray, phi_std: np.ndarray) -> np.ndarray:
        """M, Vm, G or Ṁ at standard parameters ``phi_std`` (n × n or n; a leading axis for N states).

        Per link the spatial inertia B = Σ_p φ_p B_p (6 × 6) at the link's origin: M = Σ_i J_iᵀ B_i J_i
        (+ the armature on the diagonal), ∂_v M = J̇_vᵀ B J + Jᵀ B J̇_v with J̇_v = Σ_i v_i ∂J/∂q_i, and
        Vm_kj = ½ Σ_i (∂_i M_kj + ∂_j M_ki − ∂_k M_ij) q̇_i = ½ (Ṁ + A − Aᵀ), A[:, j] = (∂M/∂q_j) q̇
        (Property 2's Christoffel form)."""
        single = np.ndim(q) == 1
        q, qd = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (q, qd))
        jacobian, d_jacobian, g = self._links(q)
        phi_links = np.asarray(phi_std, dtype=float)[self._link_rows].reshape(self.n, len(PARAMETER_KINDS))
        if name == "G":
            static = _link_gravity(jacobian[..., :3, :], jacobian[..., 3:, :], g)  # N × links × 10 × n
            found = np.einsum("slpa,lp->sa", static, phi_links)
        else:
            inertia = np.tensordot(phi_links, _INERTIA_BASIS, axes=1)  # links × 6 × 6
            weighted = inertia @ jacobian  # B J
            if name == "M":
                found = (jacobian.swapaxes(-1, -2) @ weighted).sum(axis=1) + np.diag(self._armature(phi_std))
            elif name in ("Mdot", "Vm"):
                rate = np.einsum("si,slirc->slrc", qd, d_jacobian)  # J̇ = Σ_i q̇_i ∂J/∂q_i
                half = rate.swapaxes(-1, -2) @ weighted
                found = (half + half.swapaxes(-1, -2)).sum(axis=1)  # Ṁ
                if name == "Vm":  # A[k, j] = (∂_j J)ᵀ B (J q̇) + Jᵀ B (∂_j J q̇), summed over the links
                    pushed = (inertia @ _apply(jacobian, qd)[..., None])[..., 0]  # B J q̇: N × links × 6
                    first = (pushed[:, :, None, None, :] @ d_jacobian)[..., 0, :].sum(axis=1)  # [j, k]
                    second = (weighted.swapaxes(-1, -2) @ _apply(d_jacobian, qd).swapaxes(-1, -2)).sum(axis=1)
                    a = first.swapaxes(-1, -2) + second
                    found = 0.5 * (found + a - a.swapaxes(-1, -2))
            else:
                raise KeyError(name)
        return found[0] if single else found

    def _armature(self, phi_std: np.ndarray) -> np.ndarray:
        """The armature I_a,i of each joint (0 where the file models none), from φ_std."""
        armature = np.zeros(self.n)
        for k, joint in enumerate(self._joint_kind):
            if joint is not None and joint[0] == "IA":
                armature[joint[1]] = phi_std[k]
        return armature


def _apply(matrices: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """matrices @ vector per state: (N, .., r, c) with (N, c) -> (N, .., r), the vector of state s
    broadcast over the middle axes (links, joints)."""
    shape = (len(vectors),) + (1,) * (matrices.ndim - 3) + (vectors.shape[-1], 1)
    return (matrices @ vectors.reshape(shape))[..., 0]


def _link_gravity(jv: np.ndarray, jw: np.ndarray, g: np.ndarray) -> np.ndarray:
    """G^(p) of one link's ten parameters (the inertias give none); leading axes: several links."""
    gravity = np.zeros((*jv.shape[:-2], len(PARAMETER_KINDS), jv.shape[-1]))
    gravity[..., 0, :] = -np.einsum("...r,...ra->...a", g, jv)
    # g·(J_ω[:, k] × e_c) = e_c·(g × J_ω[:, k])
    gravity[..., 1:4, :] = -np.swapaxes(np.cross(g[..., None, :], np.swapaxes(jw, -1, -2)), -1, -2)
    return gravity


def _inertia_products(jacobian: np.ndarray, twist: np.ndarray) -> np.ndarray:
    """[.., link, p] = M^(p) w = Jᵀ B_p (J w) of every link's ten parameters, given J (.. × links × 6 × n)
    and J w (``twist``, .. × links × 6): B_p (J w) for all p in one product, then Jᵀ (matmul, not a
    three-operand einsum)."""
    pushed = twist @ _BASIS_ROWS  # [.., p·6 + s] = (B_p J w)_s (B_p symmetric)
    return pushed.reshape(*twist.shape[:-1], len(PARAMETER_KINDS), 6) @ jacobian


def _christoffel_products(jacobian: np.ndarray, d_jacobian: np.ndarray, qd: np.ndarray, qr_d: np.ndarray) -> np.ndarray:
    """[state, link, p] = Vm^(p) q̇_r of every link's ten parameters, Vm^(p)_kj = ½ Σ_i (∂_i M_kj + ∂_j M_ki −
    ∂_k M_ij) q̇_i (Property 2's Christoffel form), with M^(p) = Jᵀ B_p J and ``d_jacobian`` [.., link, i] =
    ∂J/∂q_i: ½ [(∂_q̇ M) q̇_r + (∂_q̇_r M) q̇ − (q̇ᵀ ∂_k M q̇_r)_k], ∂_v M = J̇_vᵀ B J + Jᵀ B J̇_v with
    J̇_v = Σ_i v_i ∂J/∂q_i."""
    twist, twist_r = _apply(jacobian, qd), _apply(jacobian, qr_d)  # J q̇, J q̇_r

    def along(v: np.ndarray, w: np.ndarray, jw: np.ndarray) -> np.ndarray:  # (∂_v M^(p)) w
        rate = np.einsum("si,slirc->slrc", v, d_jacobian)  # J̇_v
        return _inertia_products(rate, jw) + _inertia_products(jacobian, _apply(rate, w))
    # q̇ᵀ ∂_k M q̇_r = (∂_k J q̇)ᵀ B (J q̇_r) + (J q̇)ᵀ B (∂_k J q̇_r): B_p applied to the twists once
    k = len(PARAMETER_KINDS)
    pushed_r = (twist_r @ _BASIS_ROWS).reshape(*twist_r.shape[:-1], k, 6)  # B_p J q̇_r
    pushed = (twist @ _BASIS_ROWS).reshape(*twist.shape[:-1], k, 6)  # B_p J q̇
    per_joint = (pushed_r @ _apply(d_jacobian, qd).swapaxes(-1, -2)
                 + pushed @ _apply(d_jacobian, qr_d).swapaxes(-1, -2))
    return 0.5 * (along(qd, qr_d, twist_r) + along(qr_d, qd, twist) - per_joint)


_SKEWS = np.array([[[0, 0, 0], [0, 0, -1], [0, 1, 0]],
                   [[0, 0, 1], [0, 0, 0], [-1, 0, 0]],
                   [[0, -1, 0], [1, 0, 0], [0, 0, 0]]], dtype=float)  # S(e_c): S(e_c) v = e_c × v


def _inertia_basis() -> np.ndarray:
    """B_p (6 × 6, rows and columns v then ω) with Σ_p φ_p B_p the spatial inertia at the link's origin, in
    the order of PARAMETER_KINDS: ½ ẋᵀ B ẋ = ½(m|v|² + 2ω·(h × v) + ωᵀI_oω) for ẋ = [v; ω]."""
    basis = np.zeros((len(PARAMETER_KINDS), 6, 6))
    basis[0, :3, :3] = np.eye(3)  # m
    for c in range(3):  # h_c: ωᵀ S(e_c) v, with its transpose
        basis[1 + c, 3:, :3] = _SKEWS[c]
        basis[1 + c, :3, 3:] = _SKEWS[c].T
    for index, (a, b) in INERTIA_ENTRIES.items():  # I_ab (and I_ba)
        basis[index, 3 + a, 3 + b] = basis[index, 3 + b, 3 + a] = 1.0
    return basis


_INERTIA_BASIS = _inertia_basis()
_BASIS_ROWS = _INERTIA_BASIS.transpose(2, 0, 1).reshape(6, -1)  # w @ it: [p·6 + s] = (B_p w)_s
