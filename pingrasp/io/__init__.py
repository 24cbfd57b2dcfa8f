"""Grasp files (YAML; JSON is valid YAML): :func:`load_grasp`, :func:`read_grasp_file` (:mod:`.grasp_file`),
read through the bounded file reader of :mod:`.files` and the bounded, line-numbering YAML loader of
:mod:`.yaml_lines`; the argument checks of the public functions (:mod:`.arguments`).

The names below are imported on first use (PEP 562): :mod:`.files` and :mod:`.arguments` import nothing but
:mod:`pingrasp.errors` and :mod:`pingrasp.validation`, so that every layer (hands, friction, ...) can use them
without importing the grasp-file parser, which itself imports those layers.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    ".grasp_file": ("COUPLINGS", "GraspFile", "Target", "grasp_from_dict", "load_grasp", "parse_grasp_dict",
                    "parse_target", "read_grasp_file", "read_text"),
    ".yaml_lines": ("parse_yaml",),
}
_WHERE = {name: module for module, names in _EXPORTS.items() for name in names}

__all__ = ["GraspFile", "Target", "load_grasp", "read_grasp_file", "grasp_from_dict", "parse_grasp_dict",
           "parse_target", "parse_yaml", "read_text", "COUPLINGS"]


def __getattr__(name: str):
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module 'pingrasp.io' has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
