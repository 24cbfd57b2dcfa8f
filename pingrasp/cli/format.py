"""Text and JSON formatting of the command line's reports."""

from __future__ import annotations

import json

import numpy as np

from ..results import to_json_safe

__all__ = ["axis_labels", "format_number", "format_matrix", "side_by_side", "format_vector", "format_direction",
           "print_json"]


def axis_labels(n: int) -> list[str]:
    r"""Row/column labels of an object stiffness: x y z θx θy θz (planar: x y θz).

    Examples
    --------
    >>> axis_labels(3)
    ['x', 'y', 'θz']
    >>> print("\n".join(format_matrix([[1.0, 2e-12], [2e-12, 3.0]], ["a", "b"], ["a", "b"])))
          a    b
      a   1    0
      b   0    3
    """
    return ["x", "y", "z", "θx", "θy", "θz"] if n == 6 else ["x", "y", "θz"] if n == 3 else [str(i) for i in range(n)]


def format_number(x: float, scale: float) -> str:
    if not np.isfinite(x):
        return str(x)
    if abs(x) <= 1e-10 * scale or abs(x) < 1e-300:
        return "0"
    s = f"{x:.5g}"
    return s


def format_matrix(M, rows=None, cols=None, indent: str = "  ", width: int | None = None) -> list[str]:
    """Fixed-width lines of a labelled matrix (entries below 1e-10 of the largest print as 0)."""
    M = np.atleast_2d(np.asarray(M, dtype=float))
    scale = float(np.abs(M[np.isfinite(M)]).max()) if np.isfinite(M).any() and M.size else 1.0
    cells = [[format_number(v, scale) for v in row] for row in M]
    rows = list(rows) if rows is not None else [""] * M.shape[0]
    cols = list(cols) if cols is not None else None
    w = width or max([len(c) for r in cells for c in r] + [len(c) for c in (cols or [])] + [4]) + 1
    rw = max([len(r) for r in rows] + [0])
    out = []
    if cols is not None:
        out.append(indent + " " * rw + "".join(f"{c:>{w}}" for c in cols))
    for r, row in zip(rows, cells):
        out.append(indent + f"{r:<{rw}}" + "".join(f"{c:>{w}}" for c in row))
    return out


def side_by_side(left: list[str], right: list[str], gap: str = "   |") -> list[str]:
    wl = max(len(s) for s in left) if left else 0
    n = max(len(left), len(right))
    left = left + [""] * (n - len(left))
    right = right + [""] * (n - len(right))
    return [f"{a:<{wl}}{gap}{b}" for a, b in zip(left, right)]


def format_vector(v, fmt="{:.4g}") -> str:
    return "(" + ", ".join(fmt.format(float(x)) if abs(x) > 1e-12 else "0" for x in np.asarray(v).ravel()) + ")"


def format_direction(v, labels) -> str:
    """A unit direction as its dominant components, e.g. '+0.94 y -0.34 θx'."""
    v = np.asarray(v, dtype=float)
    i = int(np.argmax(np.abs(v)))
    if v[i] < 0:
        v = -v
    parts = [(abs(x), f"{x:+.2f} {lab}") for x, lab in zip(v, labels) if abs(x) >= 0.1]
    parts.sort(key=lambda t: -t[0])
    return " ".join(p for _, p in parts) or "0"


def print_json(obj) -> None:
    """One line of strict JSON (NaN and infinities as null: JSON has no such numbers)."""
    print(json.dumps(to_json_safe(obj), indent=None, allow_nan=False))
