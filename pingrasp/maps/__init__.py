"""Workspace stiffness maps: :func:`stiffness_map` over many configurations at once (:mod:`.stiffness_map`,
fast batched kinematics in :mod:`.batch`), and :func:`write_map` (:mod:`.output`)."""

from .output import write_map
from .stiffness_map import MAP_MEASURES, MAX_MAP_POINTS, StiffnessMap, stiffness_map

__all__ = ["StiffnessMap", "stiffness_map", "write_map", "MAP_MEASURES", "MAX_MAP_POINTS"]
