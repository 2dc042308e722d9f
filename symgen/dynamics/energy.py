"""The Lagrangian dynamics evaluated numerically: M, ∂M/∂q, the Christoffel Vm, G, F_d q̇ and
the regressor columns of every standard parameter (with the drive train: armature I_a on M's
diagonal, Coulomb F_c sgn(q̇)), from compiled link Jacobians.

The dynamics stage, beside `lagrange` (the same energies, symbolically).  The kinetic
energy of link i in its own frame is T_i = ½(m|v|² + 2ω·(h × v) + ωᵀI_oω) with v = J_v,i q̇ and
ω = J_ω,i q̇ (`lagrange.link_jacobians`), so M(q) = Σ_i [m J_vᵀJ_v + J_ωᵀS(h)J_v + (J_ωᵀS(h)J_v)ᵀ
+ J_ωᵀ I_o J_ω] is linear in the standard parameters.  Only the link Jacobians and their
derivatives ∂J/∂q_k are symbolic (small, compiled once); M, its derivatives and the Christoffel
symbols Vm_kj = ½ Σ_i (∂M_kj/∂q_i + ∂M_ki/∂q_j − ∂M_ij/∂q_k) q̇_i (Property 2) are formed
numerically at each state.  This is what verification compares the generated code with: an
energy (Lagrange) formulation, independent of the Newton–Euler recursion that the code prints,
that costs O(n⁴) numbers per state and no expanded symbolic form, so it scales to
hyper-redundant arms.  G = ∂U/∂q, U = −Σ gᵀ(m o_i + R_i h_i): ∂o_i/∂q_k = R_i J_v,i[:, k] and
∂R_i/∂q_k = S(R_i J_ω,i[:, k]) R_i give G_k = −Σ_i g_iᵀ(m J_v,i[:, k] + J_ω,i[:, k] × h_i) with
g_i = R_iᵀ g.

May import: description, kinematics, numeric, the modules of its own package.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import symengine as se

from ..description import Robot
from ..kinematics import Frames
from ..numeric import lambdify_many
from .lagrange import PARAMETER_KINDS, joint_parameter_values, link_jacobians

# Per link, the index in PARAMETER_KINDS of the first moments and of the inertia entries.
FIRST_MOMENTS = (1, 2, 3)  # MX, MY, MZ
INERTIA_ENTRIES = {4: (0, 0), 5: (0, 1), 6: (0, 2), 7: (1, 1), 8: (1, 2), 9: (2, 2)}  # XX XY XZ YY YZ ZZ


@dataclass
class LinkTerms:
    """Per standard parameter p (rows of the arrays): M^(p), ∂M^(p)/∂q_k and G^(p) at one q."""

    mass: np.ndarray  # (N, n, n)
    mass_derivative: np.ndarray | None  # (N, n, n, n): [p, k] = ∂M^(p)/∂q_k (None: not computed)
    gravity: np.ndarray  # (N, n)
    joint_kind: list[tuple[str, int] | None]  # per p: ("FV" | "FC" | "IA", joint) or None (a link parameter)


class EnergyModel:
    """The Lagrangian dynamics of ``robot`` as numbers, linear in the standard parameters."""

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

    def terms(self, q: np.ndarray, derivatives: bool = True) -> LinkTerms:
        """M^(p), G^(p) and, unless ``derivatives`` is False (M and G need none), ∂M^(p)/∂q_k at ``q``."""
        n = self.n
        values = self._evaluate(q)
        mass, derivative, gravity = [], [], []
        for i, link in enumerate(self.robot.links):
            jacobian, d_jacobian, g = values[3 * i], values[3 * i + 1].reshape(n, 6, n), values[3 * i + 2].ravel()
            m, dm, gr = _link_terms(jacobian[:3], jacobian[3:], d_jacobian[:, :3], d_jacobian[:, 3:], g, derivatives)
            mass.append(m)
            derivative.append(dm)
            gravity.append(gr)
            for kind, value in joint_parameter_values(link):  # FV, FC: no inertia; IA: I_a q̈_i on M's diagonal
                if value is not None:
                    armature = np.zeros((1, n, n))
                    armature[0, i, i] = 1.0 if kind == "IA" else 0.0
                    mass.append(armature)
                    derivative.append(np.zeros((1, n, n, n)) if derivatives else None)
                    gravity.append(np.zeros((1, n)))
        return LinkTerms(np.concatenate(mass), np.concatenate(derivative) if derivatives else None,
                         np.concatenate(gravity), self._joint_kind)

    def regressor(self, q: np.ndarray, qd: np.ndarray, qr_d: np.ndarray, qr_dd: np.ndarray,
                  terms: LinkTerms | None = None) -> dict[str, np.ndarray]:
        """The columns of Ȳ_std (Eq. 19) by parts, each (n, N): "inertial" ∂(M q̈_r)/∂φ, "coriolis"
        ∂(Vm q̇_r)/∂φ with the Christoffel Vm, "static" ∂(G + F_d q̇)/∂φ."""
        t = terms or self.terms(q)
        inertial = (t.mass @ qr_dd).T
        # Vm q̇_r = ½ Σ_ij (∂_i M_kj + ∂_j M_ki − ∂_k M_ij) q̇_i q̇_r,j, as three matrix products
        d = t.mass_derivative  # [p, i, r, c] = ∂M^(p)_rc/∂q_i
        along_qd = np.tensordot(d, qd, axes=([1], [0]))  # [p, r, c] = Σ_i ∂_i M_rc q̇_i
        along_qr = np.tensordot(d, qr_d, axes=([1], [0]))  # Σ_j ∂_j M_rc q̇_r,j
        coriolis = 0.5 * ((along_qd @ qr_d) + (along_qr @ qd) - ((d @ qr_d) @ qd)).T
        static = t.gravity.T.copy()
        for p, joint in enumerate(t.joint_kind):  # F_v q̇ + F_c sgn(q̇), sgn(0) = 0
            if joint is not None and joint[0] in ("FV", "FC"):
                kind, i = joint
                static[i, p] += qr_d[i] if kind == "FV" else np.sign(qr_d[i])
        return {"inertial": inertial, "coriolis": coriolis, "static": static}

    def dynamics(self, name: str, q: np.ndarray, qd: np.ndarray, phi_std: np.ndarray) -> np.ndarray:
        """M, Vm, G or Ṁ at standard parameters ``phi_std``."""
        t = self.terms(q, derivatives=name not in ("M", "G"))
        if name == "M":
            return np.einsum("pij,p->ij", t.mass, phi_std)
        if name == "G":
            return t.gravity.T @ phi_std
        derivative = np.einsum("pkij,p->kij", t.mass_derivative, phi_std)  # [k] = ∂M/∂q_k
        if name == "Mdot":
            return np.einsum("kij,k->ij", derivative, qd)
        if name == "Vm":  # Vm_kj = ½ Σ_i (∂_i M_kj + ∂_j M_ki − ∂_k M_ij) q̇_i
            return 0.5 * (np.einsum("ikj,i->kj", derivative, qd) + np.einsum("jki,i->kj", derivative, qd)
                          - np.einsum("kij,i->kj", derivative, qd))
        raise KeyError(name)


def _link_terms(jv: np.ndarray, jw: np.ndarray, djv: np.ndarray, djw: np.ndarray, g: np.ndarray,
                derivatives: bool = True) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
    """M^(p), ∂M^(p)/∂q_k (None unless ``derivatives``: most of the work) and G^(p) of one link's ten
    parameters (order of PARAMETER_KINDS), each kind of parameter in one array operation (this runs at
    every verification state)."""
    derivative = _link_mass_derivative(jv, jw, djv, djw) if derivatives else None
    return _link_mass(jv, jw), derivative, _link_gravity(jv, jw, g)


def _link_mass_derivative(jv: np.ndarray, jw: np.ndarray, djv: np.ndarray, djw: np.ndarray) -> np.ndarray:
    """∂M^(p)/∂q_k of `_link_mass`'s terms, [p, k], from the Jacobians' derivatives (product rule)."""
    n = jv.shape[1]
    derivative = np.empty((len(PARAMETER_KINDS), n, n, n))
    d = np.einsum("kra,rb->kab", djv, jv)
    derivative[0] = d + d.transpose(0, 2, 1)
    crossed = np.einsum("crs,sb->crb", _SKEWS, jv)  # [c] = S(e_c) J_v
    d_crossed = np.einsum("crs,ksb->ckrb", _SKEWS, djv)
    d_value = np.einsum("kra,crb->ckab", djw, crossed) + np.einsum("ra,ckrb->ckab", jw, d_crossed)
    derivative[1:4] = d_value + d_value.transpose(0, 1, 3, 2)
    d_outer = np.einsum("kai,bj->abkij", djw, jw) + np.einsum("ai,kbj->abkij", jw, djw)
    for index, (a, b) in INERTIA_ENTRIES.items():
        derivative[index] = d_outer[a, a] if a == b else d_outer[a, b] + d_outer[b, a]
    return derivative


def _link_mass(jv: np.ndarray, jw: np.ndarray) -> np.ndarray:
    """M^(p) of one link's ten parameters."""
    n = jv.shape[1]
    mass = np.empty((len(PARAMETER_KINDS), n, n))
    mass[0] = jv.T @ jv  # m: ½ m|v|², M = J_vᵀJ_v
    # h = e_c: ω·(e_c × v), M = J_ωᵀS(e_c)J_v + its transpose; e_c × v = rows of S(e_c) J_v
    value = np.einsum("ra,crb->cab", jw, np.einsum("crs,sb->crb", _SKEWS, jv))
    mass[1:4] = value + value.transpose(0, 2, 1)
    outer = np.einsum("ai,bj->abij", jw, jw)  # I_o: ωᵀI_oω, entry (a, b) with its symmetric twin
    for index, (a, b) in INERTIA_ENTRIES.items():
        mass[index] = outer[a, a] if a == b else outer[a, b] + outer[b, a]
    return mass


def _link_gravity(jv: np.ndarray, jw: np.ndarray, g: np.ndarray) -> np.ndarray:
    """G^(p) of one link's ten parameters (the inertias give none)."""
    gravity = np.zeros((len(PARAMETER_KINDS), jv.shape[1]))
    gravity[0] = -g @ jv
    gravity[1:4] = -np.cross(g, jw.T).T  # g·(J_ω[:, k] × e_c) = e_c·(g × J_ω[:, k])
    return gravity


_SKEWS = np.array([[[0, 0, 0], [0, 0, -1], [0, 1, 0]],
                   [[0, 0, 1], [0, 0, 0], [-1, 0, 0]],
                   [[0, -1, 0], [1, 0, 0], [0, 0, 0]]], dtype=float)  # S(e_c): S(e_c) v = e_c × v
