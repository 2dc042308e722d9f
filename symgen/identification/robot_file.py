"""The identified robot file: the prior's kinematics, task and sections, with the identified dynamics.

Part of the identification stage.  The prior's YAML data (a prior written with `urdf:` or `mjcf:` gets its
chain written out as inline `joints`, `links` and `tool`) with:

* `physical`: each link's mass, COM and inertia about the COM from the physically consistent standard
  parameters; `viscous` and `coulomb` on every joint; the armature (as `rotor_inertia` = I_a / N² where the
  prior gives the drive train that way, else `armature`);
* `ols`, `wls`: the prior's links kept, with `viscous: 0` and `coulomb: 0` added where absent (so that
  FV_i and FC_i are base parameters of the written file, as in the estimate);
* both: `controller.phi0` the identified base parameters (by name; known parameters left to the
  links), `controller.parameter_bounds` from the confidence intervals (`estimation.confidence_bounds`)
  and `controller.Gamma` one per base parameter from the same intervals (`adaptation_gains`).

Numbers are written as plain decimals (17 significant digits where needed: `repr`).

May import: description, errors, the modules of its own package.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..description import Robot
from ..description.parser import RobotParser
from ..description.yaml_reader import read_yaml
from ..errors import printable
from .model import IdentificationModel, link_slices

INERTIA_KEYS = ("xx", "yy", "zz", "xy", "xz", "yz")


def prior_data(robot: Robot) -> dict:
    """The prior's file as data, a `urdf:` or `mjcf:` chain written out inline (its joints, links, tool)."""
    data = read_yaml(robot.path)
    for key, read in (("urdf", RobotParser.from_urdf), ("mjcf", RobotParser.from_mjcf)):
        if key in data:
            data = read(RobotParser(robot.path), data)
            data.pop(key)
            for listed in ("joints", "links"):
                data[listed] = [dict(item) for item in data[listed]]
    return data


def physical_link(values: np.ndarray) -> dict:
    """mass, com and the inertia about the COM from one link's ten standard parameters."""
    m = float(values[0])
    c = values[1:4] / m
    xx, xy, xz, yy, yz, zz = values[4:]
    about_origin = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    about_com = about_origin - m * (c @ c * np.eye(3) - np.outer(c, c))
    entries = {"xx": about_com[0, 0], "yy": about_com[1, 1], "zz": about_com[2, 2], "xy": about_com[0, 1],
               "xz": about_com[0, 2], "yz": about_com[1, 2]}
    return {"mass": m, "com": [float(v) for v in c], "inertia": {k: float(entries[k]) for k in INERTIA_KEYS}}


def identified_data(prior: Robot, model: IdentificationModel, phi: np.ndarray, bounds: tuple[np.ndarray, np.ndarray],
                    phi_std: np.ndarray | None) -> dict:
    """The identified file as data (``phi_std`` None: ols/wls, the prior's links kept)."""
    data = prior_data(prior)
    links = [dict(link) for link in data["links"]]
    for i, ((start, joint), link) in enumerate(zip(link_slices(model), links, strict=True)):
        if phi_std is None:
            link.setdefault("viscous", 0)
            link.setdefault("coulomb", 0)
            continue
        link.update(physical_link(phi_std[start:start + 10]))
        link["viscous"], link["coulomb"] = float(phi_std[joint["FV"]]), float(phi_std[joint["FC"]])
        if "IA" in joint:
            armature = float(phi_std[joint["IA"]])
            if "rotor_inertia" in link:
                link["rotor_inertia"] = armature / float(prior.links[i].gear_ratio) ** 2
            else:
                link["armature"] = armature
    data["links"] = links
    controller = dict(data.get("controller") or {})
    known = set(controller.get("known_parameters") or [])
    low, high = bounds
    controller["phi0"] = {name: float(v) for name, v in zip(model.names, phi, strict=True) if name not in known}
    controller["parameter_bounds"] = {name: [float(lo), float(hi)] for name, lo, hi
                                      in zip(model.names, low, high, strict=True) if name not in known}
    controller["Gamma"] = adaptation_gains(prior, model.names, known, bounds)
    data["controller"] = controller
    return data


def adaptation_gains(prior: Robot, names: list[str], known: set[str],
                     bounds: tuple[np.ndarray, np.ndarray]) -> list[float]:
    """Γ per base parameter (Eq. 21) from the confidence intervals: Γ_j = Γ₀ (w_j / max_k w_k)², w_j the
    half-width of parameter j's bounds and Γ₀ the prior's largest Γ (Γ₀ written for a known parameter: the
    file needs Γ > 0, and a known parameter is not adapted whatever its Γ, `controller.resolve_controller`).

    Why the square: with Γ_j ∝ w_j² the parameter term of V (Eq. 25), ½ Σ φ̃_j² / Γ_j, is the estimate's
    error in units of its own uncertainty (a Mahalanobis distance, as a Kalman filter's covariance weighs
    it), so the law moves each estimate in proportion to how little the logs pinned it down and the
    parameters of different units (kg m², N m s) are weighed consistently.  Every Γ_j ≤ Γ₀, the gain the
    prior was tuned with (`symgen tune`), so the sampled-data margin of `symgen check` cannot shrink."""
    section = prior.controller
    gamma = 1.0 if section is None else section.Gamma
    gamma0 = max(gamma) if isinstance(gamma, tuple) else float(gamma)
    half = (bounds[1] - bounds[0]) / 2
    free = [j for j, name in enumerate(names) if name not in known]
    widest = max((half[j] for j in free), default=0.0)
    return [gamma0 if name in known or widest <= 0 else float(gamma0 * (half[j] / widest) ** 2)
            for j, name in enumerate(names)]


def identified_text(data: dict, header: list[str]) -> str:
    comments = "".join(f"# {printable(line)}\n" for line in header)
    return comments + yaml.safe_dump(_plain(data), sort_keys=False, allow_unicode=True, width=100,
                                                  default_flow_style=None)


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    return value


def header_lines(prior: Path, logs: list[str], method: str) -> list[str]:
    return [f"identified by symgen identify --method {method} from {', '.join(logs)}",
            f"prior: {prior} (kinematics, task and sections kept; links, friction, controller.phi0 and "
            "parameter_bounds identified)"]
