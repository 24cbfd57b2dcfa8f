"""Fuzzing grasp files and URDFs with hypothesis (issue 13): random structures around valid files, random trees.

Property: every input either works, with finite results, or raises a :class:`pingrasp.PingraspError`; the only
warnings are :class:`pingrasp.GraspWarning` s (and numpy's RuntimeWarnings, provided the result is finite).
The runs are bounded (``max_examples``, a ``deadline``) and derandomized, so that the suite stays reproducible
and under ~30 s; set ``PINGRASP_FUZZ_EXAMPLES=2000`` (and ``PINGRASP_FUZZ_RANDOM=1`` for fresh seeds) to fuzz
harder. The URDF fuzz runs in a subprocess: a crash in Pinocchio (a SIGSEGV, as kinematic cycles used to cause)
must fail the test, not kill the test session.

hypothesis is an optional test dependency (``pip install "pingrasp[fuzz]"``); without it these tests skip.
"""

from __future__ import annotations

import copy
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import yaml  # noqa: E402

import pingrasp as pg  # noqa: E402

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
EXAMPLES = int(os.environ.get("PINGRASP_FUZZ_EXAMPLES", "120"))
SETTINGS = dict(max_examples=EXAMPLES, deadline=5000, database=None,
                derandomize=os.environ.get("PINGRASP_FUZZ_RANDOM") != "1",
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                       HealthCheck.function_scoped_fixture])
TMP = Path(tempfile.mkdtemp(prefix="pingrasp-fuzz-"))


def _check(fn):
    """The property (module docstring); the helper of test_hostile_support without pytest's fixtures."""
    sys.path.insert(0, str(HERE))
    from test_hostile_support import outcome
    return outcome(fn)


# --------------------------------------------------------------------------------------------
# grasp files
# --------------------------------------------------------------------------------------------

BASES = {name: yaml.safe_load((ROOT / "examples" / f"{name}.yaml").read_text())
         for name in ("five_bar", "jpl_rivet", "allegro_four_finger")}


def _paths(obj, prefix=()):
    out = [prefix] if prefix else []
    if isinstance(obj, dict):
        for k, v in obj.items():
            out += _paths(v, prefix + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj[:3]):
            out += _paths(v, prefix + (i,))
    return out


PATHS = {name: _paths(base) for name, base in BASES.items()}

scalars = (st.none() | st.booleans() | st.integers(-10 ** 6, 10 ** 6) | st.sampled_from([10 ** 400, -10 ** 30])
           | st.floats(allow_nan=True, allow_infinity=True) | st.sampled_from([1e308, -1e308, 5e-324, 1e-300])
           | st.text(max_size=6) | st.sampled_from(["five_bar", "jpl", "left", "f1", "point", "soft", "1e-4",
                                                    ".nan", "diag", "matrix", "\u263a"]))
values = st.recursive(scalars, lambda inner: st.lists(inner, max_size=7)
                      | st.dictionaries(st.text(max_size=8) | st.sampled_from(["diag", "matrix", "urdf", "K_e"]),
                                        inner, max_size=3), max_leaves=12)


@st.composite
def grasp_documents(draw):
    name = draw(st.sampled_from(sorted(BASES)))
    doc = copy.deepcopy(BASES[name])
    for _ in range(draw(st.integers(1, 4))):
        path = draw(st.sampled_from(PATHS[name]))
        node = doc
        try:
            for p in path[:-1]:
                node = node[p]
            op = draw(st.sampled_from(["set", "set", "delete", "add"]))
            if op == "set":
                node[path[-1]] = draw(values)
            elif op == "delete":
                del node[path[-1]]
            elif isinstance(node[path[-1]], dict):
                node[path[-1]][draw(st.text(min_size=1, max_size=8))] = draw(values)
        except (KeyError, IndexError, TypeError):
            continue             # an earlier mutation removed or replaced this path
    as_json = draw(st.booleans())
    return json.dumps(doc, allow_nan=True) if as_json else yaml.safe_dump(doc, allow_unicode=True)


@settings(**SETTINGS)
@given(grasp_documents())
def test_fuzzed_grasp_files(text):
    path = TMP / "fuzz.yaml"
    path.write_text(text, encoding="utf-8")

    def run():
        gf = pg.read_grasp_file(path)
        return pg.grasp_stiffness(gf.grasp).K_e

    _check(run)


# --------------------------------------------------------------------------------------------
# URDFs (in a subprocess: see the module docstring)
# --------------------------------------------------------------------------------------------

NAMES = ["palm", "a", "b", "c", "d", "tip"]
AXES = ["0 0 1", "1 0 0", "0 1 1", "0 0 0", "nan 0 1", "1e300 1e300 0", "0 1", "a b c", "", "1e-12 0 0", None]
LIMITS = ['<limit lower="-1" upper="1" effort="1" velocity="1"/>', '<limit lower="1" upper="-1" effort="1" velocity="1"/>',
          '<limit lower="nan" upper="1" effort="1" velocity="1"/>', '<limit lower="0" upper="0" effort="1" velocity="1"/>',
          ""]
ORIGINS = ['<origin xyz="0 0 0.1"/>', '<origin xyz="0.1 0 0" rpy="0 0 1.5707963"/>', '<origin xyz="nan 0 0"/>',
           '<origin xyz="1e400 0 0"/>', '<origin xyz="1e300 0 0"/>', ""]
TYPES = ["revolute", "revolute", "continuous", "prismatic", "fixed", "floating", "planar", "hinge"]
NUMBERS = st.sampled_from(["0", "0.5", "-2", "nan", "inf", "1e400", "1e300", "x", ""])


@st.composite
def urdf_documents(draw):
    links = draw(st.lists(st.sampled_from(NAMES), min_size=1, max_size=6))
    body = "".join(f'<link name="{ln}"/>' for ln in links)
    joints = []
    for k in range(draw(st.integers(0, 6))):
        name = draw(st.sampled_from([f"j{k}", f"j{k}", "j0", "palm", ""]))
        parent, child = draw(st.sampled_from(NAMES)), draw(st.sampled_from(NAMES))
        kind, axis = draw(st.sampled_from(TYPES)), draw(st.sampled_from(AXES))
        mimic = draw(st.sampled_from([None, None, "j0", f"j{k}", "zz"]))
        extra = "" if mimic is None else f'<mimic joint="{mimic}" multiplier="{draw(NUMBERS)}"/>'
        joints.append(name)
        body += (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
                 f'{draw(st.sampled_from(ORIGINS))}{"" if axis is None else f"<axis xyz={axis!r}/>"}'
                 f'{draw(st.sampled_from(LIMITS))}{extra}</joint>')
    for _ in range(draw(st.integers(0, 3))):
        element = draw(st.sampled_from(["finger", "finger", "default", "loop", "planar", "transmission"]))
        pick = st.sampled_from(NAMES + joints + [""])
        if element == "finger":
            body += f'<pingrasp:finger name="{draw(pick)}" tip="{draw(pick)}"/>'
        elif element == "default":
            body += f'<pingrasp:default joint="{draw(pick)}" value="{draw(NUMBERS)}"/>'
        elif element == "loop":
            body += (f'<pingrasp:loop_closure name="L" frame_a="{draw(pick)}" frame_b="{draw(pick)}" '
                     f'actuated="{draw(pick)} {draw(pick)}" passive="{draw(pick)}" reference="{draw(NUMBERS)}"/>')
        elif element == "transmission":
            kind = draw(st.sampled_from(["transmission_interface/SimpleTransmission", "DifferentialTransmission",
                                         "FourBarLinkageTransmission", "x"]))
            body += (f'<transmission name="t"><type>{kind}</type>'
                     + "".join(f'<joint name="{draw(pick)}"><mechanicalReduction>{draw(NUMBERS)}</mechanicalReduction>'
                               f'</joint>' for _ in range(draw(st.integers(0, 2))))
                     + "".join(f'<actuator name="m{i}"><mechanicalReduction>{draw(NUMBERS)}</mechanicalReduction>'
                               f'</actuator>' for i in range(draw(st.integers(0, 2)))) + "</transmission>")
        else:
            body += "<pingrasp:planar/>"
    return f'<?xml version="1.0"?><robot name="fuzz" xmlns:pingrasp="urn:pingrasp:urdf">{body}</robot>'


@settings(**{**SETTINGS, "max_examples": 2 * EXAMPLES})
@given(urdf_documents())
def urdf_fuzz_body(text):
    """Run by test_fuzzed_urdfs in a fresh interpreter."""
    path = TMP / "fuzz.urdf"
    path.write_text(text, encoding="utf-8")

    def run():
        h = pg.Hand.from_urdf(path)
        out = [h.fingertip_jacobian(None, f) for f in h.finger_names] + [h.configuration(None)]
        try:
            out.append(pg.Actuation.from_transmissions(h, 2.0).S)
        except pg.PingraspError:
            pass
        return out

    _check(run)


def test_fuzzed_urdfs():
    code = f"import sys; sys.path.insert(0, {str(HERE)!r}); import test_fuzz_inputs as t; t.urdf_fuzz_body()"
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=600)
    assert r.returncode == 0, f"exit {r.returncode} (negative: killed by a signal)\n{r.stdout[-3000:]}\n{r.stderr[-5000:]}"
