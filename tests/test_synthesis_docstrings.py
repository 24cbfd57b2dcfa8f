"""The docstring examples of the synthesis subpackage and of the identification module run (doctest).

tests/test_errors.py runs the doctests of the core modules; this file covers every module of
``pingrasp.synthesis`` (found by walking the package, so a new module is covered without editing this list)
and ``pingrasp.identification``.
"""

from __future__ import annotations

import doctest
import importlib
import pkgutil
import warnings

import pytest

import pingrasp.synthesis

MODULES = ["pingrasp.synthesis", "pingrasp.identification"]
MODULES += [f"pingrasp.synthesis.{m.name}" for m in pkgutil.iter_modules(pingrasp.synthesis.__path__)]


def test_every_synthesis_module_is_listed():
    assert {"pingrasp.synthesis.cut_qp", "pingrasp.synthesis.driver", "pingrasp.synthesis.tolerances"} <= set(MODULES)


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples_run(name):
    mod = importlib.import_module(name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        failed, attempted = doctest.testmod(mod, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert attempted > 0, f"{name} has no docstring example"
    assert failed == 0, f"doctest failures in {name}"
