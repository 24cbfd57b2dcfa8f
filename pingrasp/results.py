"""One base for every result pingrasp returns: read-only arrays, ``as_dict``, comparison that does not raise.

Results are frozen dataclasses deriving from :class:`Result` (modelled on scipy's ``OptimizeResult`` and
qpsolvers' ``Solution``: a plain record of named fields, built by the function that computed it).

* Every ndarray field is made read-only at construction (a result describes one computation; editing it in
  place would make it lie about that computation).
* ``as_dict()`` gives JSON-ready data: arrays as nested lists, numpy scalars as Python numbers, nested
  results and dataclasses as dicts. Non-finite floats stay floats here; :func:`to_json_safe` turns them
  into ``None`` for strict JSON (the CLI's ``--json``).
* ``a == b`` is True when both are the same type with equal fields (arrays compared entry by entry, NaN equal
  to NaN); it never raises. Results are not hashable.

Solver results (synthesis, identification, sliding, ...) also carry ``status`` and ``message``.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["Result", "ReadOnlyState", "to_jsonable", "to_json_safe", "freeze", "freeze_tree", "locked_copy",
           "read_only_eye"]


def freeze(a: Any) -> Any:
    """Mark an ndarray read-only (in place) and return it; other values are returned as they are."""
    if isinstance(a, np.ndarray):
        a.flags.writeable = False
    return a


def locked_copy(a: np.ndarray) -> np.ndarray:
    """A read-only copy of ``a`` (same memory order) on immutable bytes: ``setflags(write=True)`` fails on it, so a
    value cached from it (a Cholesky factor) cannot go stale through a deliberate un-freeze.

    >>> K = locked_copy(np.eye(2))
    >>> K.flags.writeable, K.flags.owndata
    (False, False)
    """
    order = "F" if a.flags.f_contiguous and not a.flags.c_contiguous else "C"
    return np.frombuffer(a.tobytes(order=order), dtype=a.dtype).reshape(a.shape, order=order)


_EYES: dict = {}


def read_only_eye(n: int) -> np.ndarray:
    """A shared read-only identity of size n (a right-hand side for LAPACK solves, which copy it).

    >>> read_only_eye(2) is read_only_eye(2), read_only_eye(2).flags.writeable
    (True, False)
    """
    I = _EYES.get(n)
    if I is None:
        I = _EYES[n] = freeze(np.eye(n))
    return I


def freeze_tree(x: Any) -> Any:
    """:func:`freeze` every ndarray in ``x``, in tuples, lists and dicts too (in place); returns ``x``.

    >>> t = freeze_tree({"a": np.zeros(2), "b": (np.ones(1), [np.eye(2)])})
    >>> t["a"].flags.writeable, t["b"][0].flags.writeable, t["b"][1][0].flags.writeable
    (False, False, False)
    """
    if isinstance(x, np.ndarray):
        x.flags.writeable = False
    elif isinstance(x, (tuple, list)):
        for v in x:
            freeze_tree(v)
    elif isinstance(x, dict):
        for v in x.values():
            freeze_tree(v)
    return x


class ReadOnlyState:
    """Mixin: an unpickled or deep-copied object's arrays are read-only again (pickle restores ``__dict__`` with
    fresh, writeable arrays, which an object that caches values derived from them must not have).

    >>> import copy
    >>> class Box(ReadOnlyState):
    ...     def __init__(self): self.a = freeze(np.zeros(2))
    >>> copy.deepcopy(Box()).a.flags.writeable        # pickle.loads(pickle.dumps(...)) likewise
    False
    """

    def __setstate__(self, state) -> None:
        slots = {}
        if isinstance(state, tuple):                   # (dict, slots) of classes with __slots__
            state, slots = state[0] or {}, state[1] or {}
        if state:
            self.__dict__.update(freeze_tree(state))
        for key, value in slots.items():
            object.__setattr__(self, key, freeze_tree(value))


def to_jsonable(x: Any) -> Any:
    """Arrays to nested lists, numpy scalars to Python numbers, dataclasses and dicts recursively.

    Examples
    --------
    >>> to_jsonable({"K": np.eye(2), "n": np.int64(3), "ok": np.bool_(True)})
    {'K': [[1.0, 0.0], [0.0, 1.0]], 'n': 3, 'ok': True}
    """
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
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        if isinstance(x, Result):
            return x.as_dict()
        return {f.name: to_jsonable(getattr(x, f.name)) for f in dataclasses.fields(x)}
    return x


def to_json_safe(x: Any) -> Any:
    """:func:`to_jsonable`, then NaN and ±inf replaced by ``None`` (strict JSON has no such tokens).

    Examples
    --------
    >>> to_json_safe({"a": [1.0, float("nan")], "b": float("inf")})
    {'a': [1.0, None], 'b': None}
    """
    x = to_jsonable(x)
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: to_json_safe(v) for k, v in x.items()}
    if isinstance(x, list):
        return [to_json_safe(v) for v in x]
    return x


def _equal(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        if a.shape != b.shape:
            return False
        try:
            return bool(np.array_equal(a, b, equal_nan=True))
        except TypeError:  # non-numeric arrays
            return bool(np.array_equal(a, b))
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return type(a) is type(b) and len(a) == len(b) and all(_equal(x, y) for x, y in zip(a, b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_equal(a[k], b[k]) for k in a)
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    try:
        return bool(a == b)
    except Exception:  # noqa: BLE001 - comparison of foreign objects must not raise
        return a is b


_FIELD_NAMES: dict = {}   # dataclass field names per Result class (dataclasses.fields costs µs per call)


def _field_names(cls) -> tuple:
    names = _FIELD_NAMES.get(cls)
    if names is None:
        names = _FIELD_NAMES[cls] = tuple(f.name for f in dataclasses.fields(cls))
    return names


@dataclasses.dataclass(frozen=True, eq=False)
class Result(ReadOnlyState):
    """Base of pingrasp's result records (see the module docstring).

    Subclasses are ``@dataclass(frozen=True, eq=False)``; fields listed in ``_private_fields`` are left out of
    ``as_dict`` (bulky intermediate data).

    Examples
    --------
    >>> @dataclasses.dataclass(frozen=True, eq=False)
    ... class R(Result):
    ...     K: np.ndarray
    ...     ok: bool
    >>> r = R(np.eye(2), True)
    >>> r.K.flags.writeable, r == R(np.eye(2), True), r == R(np.zeros((2, 2)), True), r.as_dict()
    (False, True, False, {'K': [[1.0, 0.0], [0.0, 1.0]], 'ok': True})
    """

    _private_fields = ()

    def __post_init__(self) -> None:
        for name in _field_names(type(self)):
            a = getattr(self, name)
            if type(a) is np.ndarray:
                a.setflags(write=False)
            else:
                freeze(a)

    @classmethod
    def from_values(cls, *values):
        """The result with these field values, in the fields' order: what ``cls(*values)`` gives (arrays made
        read-only), without the dataclass ``__init__`` (the constructor of the hot paths).

        Examples
        --------
        >>> @dataclasses.dataclass(frozen=True, eq=False)
        ... class R(Result):
        ...     K: np.ndarray
        ...     ok: bool
        >>> r = R.from_values(np.eye(2), True)
        >>> r == R(np.eye(2), True), r.K.flags.writeable
        (True, False)
        """
        names = _field_names(cls)
        if len(values) != len(names):
            raise TypeError(f"{cls.__name__}.from_values takes {len(names)} values, got {len(values)}")
        for a in values:
            if isinstance(a, np.ndarray):
                a.setflags(write=False)
        self = object.__new__(cls)
        self.__dict__.update(zip(names, values))
        return self

    def as_dict(self) -> dict:
        """The fields as JSON-ready data (arrays as nested lists)."""
        return {f.name: to_jsonable(getattr(self, f.name)) for f in dataclasses.fields(self)
                if f.name not in self._private_fields}

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return all(_equal(getattr(self, f.name), getattr(other, f.name)) for f in dataclasses.fields(self))

    __hash__ = None  # type: ignore[assignment]
