"""JSON-ready conversion of results (matrices as nested lists), shared by ``as_dict`` and the CLI."""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["to_jsonable"]


def to_jsonable(x):
    """Arrays to nested lists, numpy scalars to Python numbers, dataclasses and dicts recursively."""
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, (np.floating, np.integer, np.bool_)):
        return x.item()
    if isinstance(x, dict):
        return {str(k): to_jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [to_jsonable(v) for v in x]
    if isinstance(x, Path):
        return str(x)
    if hasattr(x, "__dataclass_fields__"):
        return {k: to_jsonable(getattr(x, k)) for k in x.__dataclass_fields__}
    return x
