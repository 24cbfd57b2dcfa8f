"""``.xacro`` input: expanded with the ``xacro`` package when it is installed (``pip install "pingrasp[xacro]"``),
into a temporary URDF that lives as long as the process (the hand keeps its path, for its meshes and its
transmissions); otherwise, and where the expansion fails (a ``$(find pkg)`` outside ROS), a
:class:`~pingrasp.errors.URDFError` that says how to expand the file by hand."""

from __future__ import annotations

import atexit
import shutil
import tempfile
import threading
from pathlib import Path

from ..errors import URDFError

__all__ = ["is_xacro", "expand_xacro"]

_LOCK = threading.Lock()
_CACHE: dict = {}
_DIR: list = []


def is_xacro(path: Path) -> bool:
    """Whether a path names a xacro file (``.xacro``, ``.urdf.xacro``).

    Examples
    --------
    >>> is_xacro(Path("hand.urdf.xacro")), is_xacro(Path("hand.urdf"))
    (True, False)
    """
    return path.suffix.lower() == ".xacro"


def _how(path: Path) -> str:
    out = path.name[:-len(".xacro")] if path.name.lower().endswith(".xacro") else path.stem
    out = out if out.lower().endswith(".urdf") else f"{out}.urdf"
    return f"xacro {path.name} > {out}, then load {out}"


def expand_xacro(path: Path) -> Path:
    """The URDF a xacro file expands to (a temporary file, cached by path and modification time)."""
    try:
        import xacro
    except ImportError:
        raise URDFError(f"{path.name} is a xacro file; install the xacro package to load it directly "
                        f'(pip install "pingrasp[xacro]", or pip install xacro), or expand it first: {_how(path)}') \
            from None
    if not path.is_file():
        raise URDFError(f"xacro file not found: {path}")
    key = (str(path.resolve()), path.stat().st_mtime_ns)
    with _LOCK:
        if key in _CACHE:
            return _CACHE[key]
        try:
            text = xacro.process_file(str(path)).toprettyxml(indent="  ")
        except Exception as exc:  # noqa: BLE001 - xacro raises its own and many other types
            reason = " ".join(str(exc).split())[:300] or type(exc).__name__
            raise URDFError(f"{path.name}: xacro could not expand it ({reason}); expand it where its packages are "
                            f"found: {_how(path)}") from None
        if not _DIR:
            _DIR.append(tempfile.mkdtemp(prefix="pingrasp-xacro-"))
            atexit.register(shutil.rmtree, _DIR[0], True)
        out = Path(_DIR[0]) / f"{len(_CACHE)}_{path.name[:-len('.xacro')] or 'robot'}"
        out = out.with_name(out.name if out.name.lower().endswith(".urdf") else out.name + ".urdf")
        out.write_text(text, encoding="utf-8")
        _CACHE[key] = out
        return out
