"""BLAS thread limits around pingrasp's expensive entry points (issue 11, pingrasp.threads): set inside, restored
after, counted across nesting and threads, configurable, and a no-op without threadpoolctl."""

import threading
import warnings

import numpy as np
import pytest

import pingrasp as pg
from pingrasp import threads

pytest.importorskip("threadpoolctl")


@pytest.fixture
def two_threads():
    """Give every BLAS two threads for the test (the session pins one, tests/conftest.py), then put them back."""
    libs = threads._blas_controllers()
    if not libs:
        pytest.skip("no BLAS found by threadpoolctl")
    before = [lib.get_num_threads() for lib in libs]
    for lib in libs:
        lib.set_num_threads(2)
    yield
    for lib, n in zip(libs, before):
        lib.set_num_threads(n)


def test_context_sets_and_restores(two_threads):
    assert set(threads.blas_thread_counts()) == {2}
    with pg.blas_threads(1):
        assert set(threads.blas_thread_counts()) == {1}
        with pg.blas_threads(1):                          # nested: the outer one restores
            pass
        assert set(threads.blas_thread_counts()) == {1}
    assert set(threads.blas_thread_counts()) == {2}
    with pytest.raises(RuntimeError):
        with pg.blas_threads(1):
            raise RuntimeError("restored even on errors")
    assert set(threads.blas_thread_counts()) == {2}


def test_entry_points_run_single_threaded_and_restore(two_threads, monkeypatch):
    seen = []
    monkeypatch.setattr(pg.batch_analysis.np.linalg, "eigh", _spy(np.linalg.eigh, seen))
    pg.batch_analyze(np.stack([np.eye(6)] * 3))
    assert seen and set(seen[0]) == {1}
    assert set(threads.blas_thread_counts()) == {2}


def _spy(fn, seen):
    def wrapped(*a, **k):
        seen.append(threads.blas_thread_counts())
        return fn(*a, **k)
    return wrapped


def test_concurrent_calls_restore_the_threads(two_threads):
    K = np.stack([np.eye(6) * (k + 1) for k in range(50)])
    errors = []

    def work():
        try:
            for _ in range(20):
                pg.batch_analyze(K)
        except Exception as exc:  # noqa: BLE001 - reported below
            errors.append(exc)

    ts = [threading.Thread(target=work) for _ in range(4)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    assert not errors and set(threads.blas_thread_counts()) == {2}


def test_configuration_and_missing_threadpoolctl(monkeypatch, two_threads):
    for value, expected in (("1", 1), ("3", 3), ("off", None), ("0", None), ("junk", 1)):
        monkeypatch.setenv("PINGRASP_BLAS_THREADS", value)
        assert threads._configured() == expected
    monkeypatch.setattr(threads, "_LIMIT", None)      # PINGRASP_BLAS_THREADS=off: the BLAS is left alone
    seen = []
    threads.single_threaded_blas(lambda: seen.append(threads.blas_thread_counts()))()
    assert set(seen[0]) == {2}
    monkeypatch.setitem(threads._state, "controllers", ())   # no threadpoolctl: no-ops
    assert not threads.available() and threads.blas_thread_counts() == []
    with pg.blas_threads(1):
        pass
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert pg.batch_analyze(np.eye(6)[None]).force_closure.tolist() == [True]
