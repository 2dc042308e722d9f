"""URDF in: the serial chain from a base link to a tip link of a URDF file, as a symgen robot file.

Part of the description stage (`symgen import` and the robot file's `urdf:` key).  The package's
modules: :mod:`.chain` (the read, the chain and its links, the snaps, the YAML).

May import: the modules of its own package.
"""

from __future__ import annotations

from .chain import Chain, Snap, UrdfError, chain_yaml, read_chain, rpy_matrix, snap_angle

__all__ = ["Chain", "Snap", "UrdfError", "chain_yaml", "read_chain", "rpy_matrix", "snap_angle"]
