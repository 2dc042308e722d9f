"""MJCF in: the serial chain from a base body to a tip body of a MuJoCo model, as a symgen robot file.

Part of the description stage (`symgen import ARM.xml` and the robot file's `mjcf:` key).  The
package's modules, in the order a model goes through them: :mod:`.files` (the XML, its includes and
assets read safely, before MuJoCo opens anything) and :mod:`.reader` (MuJoCo's compiler, and the
compiled model as the kinematic tree of the URDF import).  The chain itself, fixed and off-chain
bodies merged, the placeholder task and the simulation start, is the URDF import's
(:func:`symgen.description.urdf.chain.chain_from_tree`), and so is the robot file it becomes
(:func:`symgen.description.urdf.chain_yaml`).

MuJoCo's numbers are float64, not literals: an angle is made exact only within ``MJCF_SNAP``
(1e-9 rad) of a multiple of π/12, the float64 of that multiple after MuJoCo's own arithmetic
(a quaternion `0 0 1 0` gives π to the last bit).

May import: the URDF import (:mod:`symgen.description.urdf`) and the modules of its own package.
"""

from __future__ import annotations

from pathlib import Path

from ..urdf.chain import Chain, chain_from_tree
from .files import MjcfError, is_mjcf
from .reader import MjcfTree

MJCF_SNAP = 1e-9  # rad


def read_mjcf_chain(path: str | Path, base: str, tip: str | None = None,
                    asset_dirs: tuple[str | Path, ...] = ()) -> tuple[Chain, MjcfTree]:
    """The chain base → tip of the MJCF model at ``path`` (``tip`` None: the only candidate tip), and the
    compiled tree (its MuJoCo model: the reference the import is checked against); ``asset_dirs``:
    folders outside the model's own from which its meshes may be read (`--asset-dir`)."""
    tree = MjcfTree(Path(path), tuple(Path(d) for d in asset_dirs))
    tree.require_link(base, "base")
    if tip is not None:
        tree.check_chain(base, tip)
    elif not tree.candidate_tips(base):
        tree.check_below(base)
    chain = chain_from_tree(tree, base, tip, MJCF_SNAP, kind="MJCF", gravity=tree.gravity_in(base))
    tree.check_chain(base, chain.tip)
    chain.notes = tree.not_modelled(chain.joint_names)
    return chain, tree


__all__ = ["MJCF_SNAP", "MjcfError", "MjcfTree", "is_mjcf", "read_mjcf_chain"]
