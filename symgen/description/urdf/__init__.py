"""URDF in: the serial chain from a base link to a tip link of a URDF file, as a symgen robot file.

Part of the description stage (`symgen import` and the robot file's `urdf:` key).  The package's
modules, in the order a file goes through them: :mod:`.reader` (the safe XML read and the validation
of links and joints), :mod:`.chain` (the chain base -> tip, fixed links merged), with :mod:`.snap`
(angles snapped to exact multiples of π/12) and :mod:`.placeholder` (the placeholder task: the rows
and held joints that keep J̄ well conditioned), and :mod:`.to_yaml` (the chain as a commented robot
file, with the gains `symgen import` proposes).

May import: the modules of its own package.
"""

from __future__ import annotations

from .chain import Chain, read_chain
from .placeholder import Placeholder, choose_task
from .reader import UrdfError, rpy_matrix
from .snap import Snap, snap_angle, snap_rule
from .to_yaml import chain_yaml

__all__ = ["Chain", "Placeholder", "Snap", "UrdfError", "chain_yaml", "choose_task", "read_chain", "rpy_matrix",
           "snap_angle", "snap_rule"]
