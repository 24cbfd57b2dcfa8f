"""Typed fields of a parsed YAML document, with errors that name the file, the line and the field.

The checks of matrices (symmetric, positive definite, ...) are those of :mod:`pingrasp.validation`, with their
messages placed at the field. Numbers are limited to ±1e100 and positive ones to at least 1e-100
(:data:`pingrasp.io.arguments.MAX_MAGNITUDE`, :data:`~pingrasp.io.arguments.MIN_POSITIVE`).
"""

from __future__ import annotations

import difflib
import math
from pathlib import Path
from typing import Mapping

import numpy as np

from ..errors import GraspFileError, InvalidGraspError
from ..validation import check_positive_definite, check_positive_semidefinite, check_symmetric
from .arguments import MAX_MAGNITUDE, MIN_POSITIVE

__all__ = ["FieldReader", "describe", "field_path"]



def field_path(path: tuple) -> str:
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out


class FieldReader:
    r"""Reads typed fields of a parsed YAML document; every error names the source, the line and the field path.

    Examples
    --------
    >>> from pingrasp.io.yaml_lines import parse_yaml
    >>> r = FieldReader("g.yaml", parse_yaml("a: [1, 2, x]\n", "g.yaml"), Path("."))
    >>> r.vector(r.root["a"], ("a",), 3)
    Traceback (most recent call last):
    ...
    pingrasp.errors.GraspFileError: g.yaml, line 1: a[2]: must be a number, got 'x'
    """

    def __init__(self, source: str, root, base_dir: Path):
        self.source = source
        self.root = root
        self.base_dir = base_dir

    # ---- errors ------------------------------------------------------------------------

    def _line(self, path: tuple) -> int | None:
        node, line = self.root, None
        for p in path:
            lines = getattr(node, "lines", None)
            try:
                if isinstance(node, dict) and p in node:
                    line = lines.get(p, line) if lines else line
                    node = node[p]
                elif isinstance(node, list) and isinstance(p, int) and 0 <= p < len(node):
                    line = lines[p] if lines else line
                    node = node[p]
                else:
                    break
            except (TypeError, IndexError):
                break
        return line

    def error(self, path: tuple, msg: str) -> GraspFileError:
        line = self._line(path)
        where = f", line {line}" if line is not None else ""
        field = f" {field_path(path)}:" if path else ""
        return GraspFileError(f"{self.source}{where}:{field} {msg}")

    # ---- generic checks ----------------------------------------------------------------

    def mapping(self, value, path, keys, required=()):
        if not isinstance(value, Mapping):
            raise self.error(path, f"must be a mapping with keys {', '.join(keys)}, got {describe(value)}")
        for k in value:
            if k not in keys:
                close = difflib.get_close_matches(str(k), keys, n=1, cutoff=0.6)
                hint = f" (did you mean {close[0]!r}?)" if close else f"; allowed keys: {', '.join(keys)}"
                raise self.error(path + (k,), f"unknown key {k!r}{hint}")
        for k in required:
            if k not in value or value[k] is None:
                raise self.error(path, f"missing required key {k!r}")
        return value

    def number(self, value, path, positive=False, nonnegative=False) -> float:
        if isinstance(value, bool) or value is None:
            raise self.error(path, f"must be a number, got {describe(value)}")
        if isinstance(value, str):
            text = value.strip().lower()
            text = {".nan": "nan", ".inf": "inf", "+.inf": "inf", "-.inf": "-inf"}.get(text, text)
            try:
                value = float(text)
            except ValueError:
                raise self.error(path, f"must be a number, got {value!r}") from None
        if not isinstance(value, (int, float)):
            raise self.error(path, f"must be a number, got {describe(value)}")
        try:
            x = float(value)
        except OverflowError:   # an integer with hundreds of digits
            raise self.error(path, f"must be a finite number, got an integer of {len(str(value))} digits") from None
        if not math.isfinite(x):
            raise self.error(path, f"must be finite, got {x}")
        if abs(x) > MAX_MAGNITUDE:
            raise self.error(path, f"{x:g} is too large: numbers are limited to ±{MAX_MAGNITUDE:g} (SI units; larger "
                                   "values overflow in the stiffness products)")
        if positive and x <= 0:
            raise self.error(path, f"must be positive, got {x:g}")
        if positive and x < MIN_POSITIVE:
            raise self.error(path, f"{x:g} is too small: a positive quantity must be at least {MIN_POSITIVE:g}")
        if nonnegative and x < 0:
            raise self.error(path, f"must be non-negative, got {x:g}")
        return x

    def string(self, value, path) -> str:
        if not isinstance(value, str) or not value:
            raise self.error(path, f"must be a non-empty string, got {describe(value)}")
        return value

    def vector(self, value, path, sizes, what="") -> np.ndarray:
        sizes = (sizes,) if isinstance(sizes, int) else tuple(sizes)
        want = " or ".join(map(str, sizes))
        if not isinstance(value, list):
            raise self.error(path, f"must be a list of {want} numbers{what}, got {describe(value)}")
        if len(value) not in sizes:
            raise self.error(path, f"must have {want} entries{what}, got {len(value)}")
        return np.array([self.number(v, path + (i,)) for i, v in enumerate(value)])

    def matrix(self, value, path, n) -> np.ndarray:
        if not isinstance(value, list) or not value or not all(isinstance(r, list) for r in value):
            raise self.error(path, f"must be a {n}x{n} matrix (a list of {n} rows), got {describe(value)}")
        if len(value) != n:
            raise self.error(path, f"must be {n}x{n}, got {len(value)} rows")
        for i, row in enumerate(value):
            if len(row) != n:
                raise self.error(path + (i,), f"row {i} must have {n} entries, got {len(row)}")
        return np.array([[self.number(v, path + (i, j)) for j, v in enumerate(row)] for i, row in enumerate(value)])

    def symmetric(self, M, path, definite: str | None = None) -> np.ndarray:
        check = {None: check_symmetric, "pd": check_positive_definite, "psd": check_positive_semidefinite}[definite]
        try:
            return check(M, "the matrix")
        except InvalidGraspError as exc:  # the validator's message, placed at the field
            raise self.error(path, str(exc).removeprefix("the matrix ")) from None

    def square(self, value, path, n, definite, allow_diag=True, allow_matrix=True, what="") -> np.ndarray:
        """``{diag: [n]}`` or ``{matrix: n×n}`` (or a bare n×n list of rows)."""
        keys = tuple(k for k, ok in (("diag", allow_diag), ("matrix", allow_matrix)) if ok)
        if isinstance(value, list) and allow_diag and not any(isinstance(v, list) for v in value):
            return self.square({"diag": value}, path, n, definite, what=what)
        if isinstance(value, list) and allow_matrix:
            M = self.matrix(value, path, n)
            return self.symmetric(M, path, definite)
        self.mapping(value, path, keys)
        given = [k for k in keys if k in value]
        if len(given) != 1:
            raise self.error(path, f"give exactly one of {' or '.join(keys)}{what}")
        k = given[0]
        if k == "diag":
            d = self.vector(value[k], path + (k,), n, what)
            M = np.diag(d)
            if definite == "pd" and np.any(d <= 0):
                i = int(np.argmin(d))
                raise self.error(path + (k, i), f"must be positive, got {d[i]:g}")
            if definite == "psd" and np.any(d < 0):
                i = int(np.argmin(d))
                raise self.error(path + (k, i), f"must be non-negative, got {d[i]:g}")
            return M
        return self.symmetric(self.matrix(value[k], path + (k,), n), path + (k,), definite)


def describe(value) -> str:
    if value is None:
        return "nothing"
    if isinstance(value, bool):
        return f"{str(value).lower()}"
    if isinstance(value, (int, float)):
        return f"the number {value!r}"
    if isinstance(value, str):
        return f"the string {value!r}"
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    return type(value).__name__
