"""Hands: URDF loading with checks (:mod:`.urdf`), where hands come from (:mod:`.registry`), closed loops and
their batched solver (:mod:`.loops`), vectorised chain kinematics (:mod:`.chain_kinematics`), the checks of a
hand's inputs (:mod:`.inputs`), hands on arms (:mod:`.reduction`), and the immutable :class:`Hand`
(:mod:`.model`)."""

from .loops import LoopClosure, LoopSolver
from .model import Hand
from .registry import bundled_hands, example_robot_data_hands
from .urdf import PINGRASP_URDF_NS, UrdfDescription, read_urdf

__all__ = ["Hand", "LoopClosure", "LoopSolver", "bundled_hands", "example_robot_data_hands", "PINGRASP_URDF_NS",
           "UrdfDescription", "read_urdf"]
