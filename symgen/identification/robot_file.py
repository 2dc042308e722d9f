"""The identified robot file: the prior's kinematics, task and sections, with the identified dynamics.

Part of the identification stage.  The prior's YAML data (a prior written with `urdf:` gets its chain
written out as inline `joints`, `links` and `tool`) with:

* `physical`: each link's mass, COM and inertia about the COM from the physically consistent standard
  parameters; `viscous` and `coulomb` on every joint; the armature (as `rotor_inertia` = I_a / N² where the
  prior gives the drive train that way, else `armature`);
* `ols`, `wls`: the prior's links kept, with `viscous: 0` and `coulomb: 0` added where absent (so that
  FV_i and FC_i are base parameters of the written file, as in the estimate);
* both: `controller.phi0` the identified base parameters (by name; known parameters left to the
  links) and `controller.parameter_bounds` from the confidence intervals (`estimation.confidence_bounds`).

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
    """The prior's file as data, a `urdf:` chain written out inline."""
    data = read_yaml(robot.path)
    if "urdf" in data:
        data = RobotParser(robot.path).from_urdf(data)
        data.pop("urdf")
        for key in ("joints", "links"):
            data[key] = [dict(item) for item in data[key]]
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
    gamma = controller.get("Gamma")
    if isinstance(gamma, list) and len(gamma) != model.p:  # one per base parameter of the prior: FV, FC added
        controller["Gamma"] = max(float(v) for v in gamma if isinstance(v, (int, float))) if gamma else 1
    data["controller"] = controller
    return data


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
