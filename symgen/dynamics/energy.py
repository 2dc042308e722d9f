"""The Lagrangian dynamics evaluated numerically: M, ∂M/∂q, the Christoffel Vm, G, F_d q̇ and
the regressor columns of every standard parameter (with the drive train: armature I_a on M's
diagonal, Coulomb F_c sgn(q̇)), from compiled link Jacobians.

The dynamics stage, beside `lagrange` (the same energies, symbolically).  The kinetic
energy of link i in its own frame is T_i = ½(m|v|² + 2ω·(h × v) + ωᵀI_oω) with v = J_v,i q̇ and
ω = J_ω,i q̇ (`lagrange.link_jacobians`), so M(q) = Σ_i [m J_vᵀJ_v + J_ωᵀS(h)J_v + (J_ωᵀS(h)J_v)ᵀ
+ J_ωᵀ I_o J_ω] is linear in the standard parameters.  Only the link Jacobians and their
derivatives ∂J/∂q_k are symbolic (small, compiled once); M, its derivatives and the Christoffel
symbols Vm_kj = ½ Σ_i (∂M_kj/∂q_i + ∂M_ki/∂q_j − ∂M_ij/∂q_k) q̇_i (Property 2) are formed
numerically at each state; the regressor's columns (`EnergyModel.regressor`) write M^(p) = Jᵀ B_p J with
J = [J_v; J_ω] and B_p the parameter's basis of the spatial inertia, and contract ∂J/∂q with q̇ and q̇_r
before any product, so they never form the n × n × n ∂M/∂q.  This is what verification compares the
generated code with: an energy (Lagrange) formulation, independent of the Newton–Euler recursion that the code prints,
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

    def regressor(self, q: np.ndarray, qd: np.ndarray, qr_d: np.ndarray, qr_dd: np.ndarray) -> dict[str, np.ndarray]:
        """The columns of Ȳ_std (Eq. 19) by parts, each (n, N): "inertial" ∂(M q̈_r)/∂φ, "coriolis"
        ∂(Vm q̇_r)/∂φ with the Christoffel Vm, "static" ∂(G + F_d q̇)/∂φ.

        Per link, M^(p) = Jᵀ B_p J with J = [J_v; J_ω] and B_p the parameter's 6 × 6 basis of the spatial
        inertia (`_INERTIA_BASIS`), so Vm q̇_r = ½ Σ_ij (∂_i M_kj + ∂_j M_ki − ∂_k M_ij) q̇_i q̇_r,j is
        formed from ∂J/∂q contracted with q̇ and q̇_r first, never from the n × n × n ∂M/∂q (`terms`):
        O(n²) numbers per parameter instead of O(n³)."""
        n, links = self.n, len(self.robot.links)
        values = self._evaluate(q)
        jacobian = np.array([values[3 * i] for i in range(links)])  # [link] = [J_v; J_ω], 6 × n
        d_jacobian = np.array([values[3 * i + 1].reshape(n, 6, n) for i in range(links)])  # [link, k] = ∂J/∂q_k
        g = np.array([values[3 * i + 2].ravel() for i in range(links)])  # [link] = g in its frame
        inertial = _inertia_products(jacobian, jacobian @ qr_dd)
        coriolis = _christoffel_products(jacobian, d_jacobian, qd, qr_d)
        static = _link_gravity(jacobian[:, :3], jacobian[:, 3:], g)
        kinds = self._joint_kind  # per standard parameter: None (a link's ten, link by link) or (kind, joint)
        link_rows = [k for k, joint in enumerate(kinds) if joint is None]
        out = {name: np.zeros((len(kinds), n)) for name in ("inertial", "coriolis", "static")}
        for name, of_links in (("inertial", inertial), ("coriolis", coriolis), ("static", static)):
            out[name][link_rows] = of_links.reshape(-1, n)
        for k, joint in enumerate(kinds):  # F_v q̇_r, F_c sgn(q̇_r) (sgn(0) = 0), I_a q̈_r,i
            if joint is not None:
                kind, i = joint
                part, value = {"IA": ("inertial", qr_dd[i]), "FV": ("static", qr_d[i]),
                               "FC": ("static", np.sign(qr_d[i]))}[kind]
                out[part][k, i] = value
        return {name: rows.T for name, rows in out.items()}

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
    """G^(p) of one link's ten parameters (the inertias give none); leading axes: several links."""
    gravity = np.zeros((*jv.shape[:-2], len(PARAMETER_KINDS), jv.shape[-1]))
    gravity[..., 0, :] = -np.einsum("...r,...ra->...a", g, jv)
    # g·(J_ω[:, k] × e_c) = e_c·(g × J_ω[:, k])
    gravity[..., 1:4, :] = -np.swapaxes(np.cross(g[..., None, :], np.swapaxes(jw, -1, -2)), -1, -2)
    return gravity


def _inertia_products(jacobian: np.ndarray, twist: np.ndarray) -> np.ndarray:
    """[link, p] = M^(p) w = Jᵀ B_p (J w) of every link's ten parameters, given J (links × 6 × n) and
    J w (``twist``, links × 6)."""
    return np.einsum("lsa,pst,lt->lpa", jacobian, _INERTIA_BASIS, twist)


def _christoffel_products(jacobian: np.ndarray, d_jacobian: np.ndarray, qd: np.ndarray, qr_d: np.ndarray) -> np.ndarray:
    """[link, p] = Vm^(p) q̇_r of every link's ten parameters, Vm^(p)_kj = ½ Σ_i (∂_i M_kj + ∂_j M_ki −
    ∂_k M_ij) q̇_i (Property 2's Christoffel form), with M^(p) = Jᵀ B_p J and ``d_jacobian`` [link, i] =
    ∂J/∂q_i: ½ [(∂_q̇ M) q̇_r + (∂_q̇_r M) q̇ − (q̇ᵀ ∂_k M q̇_r)_k], ∂_v M = J̇_vᵀ B J + Jᵀ B J̇_v with
    J̇_v = Σ_i v_i ∂J/∂q_i."""
    def along(v: np.ndarray, w: np.ndarray) -> np.ndarray:  # (∂_v M^(p)) w
        rate = np.einsum("i,lirc->lrc", v, d_jacobian)  # J̇_v
        return (np.einsum("lsa,pst,lt->lpa", rate, _INERTIA_BASIS, jacobian @ w)
                + np.einsum("lsa,pst,lt->lpa", jacobian, _INERTIA_BASIS, rate @ w))
    per_joint = (np.einsum("lks,pst,lt->lpk", d_jacobian @ qd, _INERTIA_BASIS, jacobian @ qr_d)
                 + np.einsum("ls,pst,lkt->lpk", jacobian @ qd, _INERTIA_BASIS, d_jacobian @ qr_d))  # q̇ᵀ ∂_k M q̇_r
    return 0.5 * (along(qd, qr_d) + along(qr_d, qd) - per_joint)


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
