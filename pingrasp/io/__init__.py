"""Grasp files (YAML; JSON is valid YAML): :func:`load_grasp`, :func:`read_grasp_file` (:mod:`.grasp_file`),
read through the bounded, line-numbering YAML loader of :mod:`.yaml_lines`."""

from .grasp_file import (COUPLINGS, GraspFile, Target, grasp_from_dict, load_grasp, parse_grasp_dict, parse_target,
                         read_grasp_file)
from .yaml_lines import parse_yaml

__all__ = ["GraspFile", "Target", "load_grasp", "read_grasp_file", "grasp_from_dict", "parse_grasp_dict",
           "parse_target", "parse_yaml", "COUPLINGS"]
