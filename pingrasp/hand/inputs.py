"""Checks of the inputs of :class:`~pingrasp.hand.Hand` (argument types of ``Hand.from_urdf``, configurations,
models without movable joints): a clear :class:`~pingrasp.errors.URDFError` or
:class:`~pingrasp.errors.InvalidGraspError` instead of an error deep inside Pinocchio (or a crash: Pinocchio's
frame Jacobians segfault on a model without movable joints).

Examples
--------
>>> finite_vector([0.1, 0.2], "q", 2).tolist()
[0.1, 0.2]
>>> from_urdf_arguments(None, "/opt/meshes", None, None, None)[1]
['/opt/meshes']
>>> from_urdf_arguments(None, None, None, None, "no")
Traceback (most recent call last):
...
pingrasp.errors.URDFError: planar must be True, False or None (the file decides), got 'no'
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import numpy as np
import pinocchio as pin

from ..errors import URDFError
from ..validation import finite_vector

__all__ = ["check_movable", "finite_vector", "from_urdf_arguments"]


def check_movable(model: pin.Model, where: str) -> None:
    """A hand has at least one movable joint (Pinocchio's frame Jacobians crash the interpreter on a model
    with none: found by fuzzing, a URDF of one link)."""
    if model.nv == 0:
        raise URDFError(f"{where}: the robot has no movable joint (revolute, continuous or prismatic); a hand needs "
                        "at least one")


def from_urdf_arguments(fingertips, package_dirs, name, root, planar):
    """Check the types of :meth:`Hand.from_urdf`'s optional arguments (a string where a list is expected would
    otherwise be read character by character; ``planar="no"`` would be true)."""
    if fingertips is not None:
        if not isinstance(fingertips, Mapping):
            raise URDFError(f"fingertips must be a mapping finger name -> tip frame, got {fingertips!r:.80}")
        fingertips = dict(fingertips)
    if isinstance(package_dirs, (str, Path)):
        package_dirs = [str(package_dirs)]
    elif package_dirs is not None:
        if not isinstance(package_dirs, (list, tuple)) or not all(isinstance(d, (str, Path)) for d in package_dirs):
            raise URDFError(f"package_dirs must be a list of folders, got {package_dirs!r:.80}")
        package_dirs = [str(d) for d in package_dirs]
    for label, value in (("name", name), ("root", root)):
        if value is not None and (not isinstance(value, str) or not value):
            raise URDFError(f"{label} must be a non-empty string, got {value!r:.80}")
    if planar is not None and not isinstance(planar, (bool, np.bool_)):
        raise URDFError(f"planar must be True, False or None (the file decides), got {planar!r:.80}")
    return fingertips, package_dirs, planar
