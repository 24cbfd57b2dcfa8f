"""Compatibility alias: :func:`to_jsonable` lives in :mod:`pingrasp.results`."""

from .results import to_json_safe, to_jsonable

__all__ = ["to_jsonable", "to_json_safe"]
