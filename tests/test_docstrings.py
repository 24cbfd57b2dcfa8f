"""Every module's docstring examples run (numpy-style ``Examples`` sections are part of the documentation)."""

import doctest
import importlib
import pkgutil

import pytest

import pingrasp

MODULES = sorted(m.name for m in pkgutil.walk_packages(pingrasp.__path__, "pingrasp."))


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples_run(name):
    mod = importlib.import_module(name)
    failed, _ = doctest.testmod(mod, optionflags=doctest.NORMALIZE_WHITESPACE | doctest.ELLIPSIS)
    assert failed == 0, f"doctest failures in {name}"


def test_every_module_has_examples():
    """Doctests in every module that defines public functions or classes (issue 8)."""
    missing = []
    for name in MODULES:
        mod = importlib.import_module(name)
        public = [getattr(mod, n) for n in getattr(mod, "__all__", [])]
        own = [o for o in public if getattr(o, "__module__", None) == name]
        if own and not doctest.DocTestFinder().find(mod) or own and not any(
                t.examples for t in doctest.DocTestFinder().find(mod)):
            missing.append(name)
    assert not missing, f"modules without a runnable example: {missing}"
