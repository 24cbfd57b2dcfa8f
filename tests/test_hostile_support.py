"""Helpers of the hostile-input tests (issue 13): URDF builders, the outcome contract, a strict JSON reader.

The contract every hostile test checks (docs/robustness.md): an input either works, with finite results, or
raises a :class:`pingrasp.PingraspError` whose message names what to fix; warnings are
:class:`pingrasp.GraspWarning` s; the command line exits 2 with one line. These helpers say so in one call.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import pingrasp as pg

NS = 'xmlns:pingrasp="urn:pingrasp:urdf"'
LIMIT = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'
ROOT = Path(__file__).resolve().parent.parent


def link(name: str) -> str:
    return f'<link name="{name}"/>'


def joint(name: str, parent: str, child: str, *, kind: str = "revolute", axis: str | None = "0 0 1",
          limit: str = LIMIT, origin: str = '<origin xyz="0 0 0.1"/>', extra: str = "") -> str:
    ax = f'<axis xyz="{axis}"/>' if axis is not None else ""
    lim = limit if kind in ("revolute", "prismatic") else ""
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>{origin}{ax}{lim}'
            f'{extra}</joint>')


def chain(n: int, prefix: str = "l") -> str:
    """A serial chain palm -> l0 -> ... -> l{n-1} of revolute joints lj0 ... lj{n-1}."""
    body, prev = link("palm"), "palm"
    for i in range(n):
        body += link(f"{prefix}{i}") + joint(f"{prefix}j{i}", prev, f"{prefix}{i}")
        prev = f"{prefix}{i}"
    return body


def urdf(folder: Path, body: str, name: str = "hostile") -> Path:
    """Write ``<robot name=...>body</robot>`` (with the pingrasp namespace) to ``folder/name.urdf``."""
    path = Path(folder) / f"{name}.urdf"
    path.write_text(f'<?xml version="1.0"?>\n<robot name="{name}" {NS}>{body}</robot>', encoding="utf-8")
    return path


CYCLE = (link("palm") + link("a") + joint("j1", "palm", "a") + joint("j2", "a", "palm"))   # crashed urdfdom


def finite(obj, depth: int = 0) -> bool:
    """Every float in a result (arrays, numbers, dataclass fields, containers) is finite."""
    import dataclasses
    if depth > 5 or obj is None or isinstance(obj, (str, bytes, bool)):
        return True
    if isinstance(obj, float):
        return math.isfinite(obj)
    if isinstance(obj, np.ndarray):
        return obj.dtype.kind not in "fc" or bool(np.isfinite(obj).all())
    if isinstance(obj, (list, tuple)):
        return all(finite(x, depth + 1) for x in obj)
    if isinstance(obj, dict):
        return all(finite(x, depth + 1) for x in obj.values())
    if dataclasses.is_dataclass(obj):
        return all(finite(getattr(obj, f.name), depth + 1) for f in dataclasses.fields(obj))
    return True


def outcome(fn):
    """Run ``fn()`` under the contract: returns ``("ok", result)`` or ``("error", exc)`` for a PingraspError;
    any other exception, a warning that is not a GraspWarning, or a non-finite result fails the test."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        warnings.simplefilter("ignore", DeprecationWarning)
        try:
            result = fn()
        except pg.PingraspError as exc:
            out = ("error", exc)
        else:
            out = ("ok", result)
    foreign = [w for w in caught if not issubclass(w.category, (pg.GraspWarning, RuntimeWarning))]
    assert not foreign, [f"{w.category.__name__}: {w.message}" for w in foreign]
    if out[0] == "ok":
        assert finite(out[1]), f"non-finite result {out[1]!r:.300}"
    return out


def raises_clear(fn, match: str | None = None, exc=pg.PingraspError):
    """``fn()`` raises ``exc`` (a PingraspError) whose one-line message matches ``match``."""
    with pytest.raises(exc, match=match) as info:
        fn()
    assert "\n" not in str(info.value).strip() or match is None
    return info.value


def strict_json(text: str):
    """json.loads that refuses NaN and Infinity (not JSON: Python's json writes them by default)."""
    def refuse(token):
        raise ValueError(f"non-standard JSON token {token}")
    return json.loads(text, parse_constant=refuse)


def run_cli(*args, timeout: float = 120, **kwargs) -> subprocess.CompletedProcess:
    """``pingrasp ARGS`` in a fresh interpreter (this tree first on the path)."""
    import os
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    code = "import sys; from pingrasp.cli import main; sys.exit(main())"
    return subprocess.run([sys.executable, "-c", code, *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, env=env, **kwargs)


def one_error_line(stderr: str) -> str:
    """The single ``pingrasp: error:`` line of a failed command (warnings aside); fails otherwise."""
    lines = [ln for ln in stderr.splitlines() if ln.strip() and not ln.startswith("pingrasp: warning:")]
    assert len(lines) == 1 and lines[0].startswith("pingrasp: error: "), stderr
    assert "Traceback" not in stderr
    return lines[0]


# --------------------------------------------------------------------------------------------
# the helpers' own checks
# --------------------------------------------------------------------------------------------

def test_builders_make_a_loadable_hand(tmp_path):
    h = pg.Hand.from_urdf(urdf(tmp_path, chain(3) + '<pingrasp:finger name="f" tip="l2"/>'))
    assert h.actuated_joint_names == ("lj0", "lj1", "lj2") and h.finger_names == ["f"]
    assert outcome(lambda: h.fingertip_jacobian(None, "f"))[0] == "ok"


def test_the_contract_helpers_fail_on_foreign_exceptions_and_nan():
    assert outcome(lambda: pg.analyze("K"))[0] == "error"
    with pytest.raises(AssertionError, match="non-finite"):
        outcome(lambda: np.array([np.nan]))
    with pytest.raises(ZeroDivisionError):
        outcome(lambda: 1 / 0)
    with pytest.raises(ValueError, match="NaN"):
        strict_json('{"a": NaN}')
    assert strict_json('{"a": null}') == {"a": None}
