"""BLAS threads around pingrasp's dense linear algebra (issue 11).

A multithreaded BLAS (OpenBLAS's default: one thread per core) speeds up large matrix products and slows down the
many medium-sized ones of pingrasp's iterative and batched algorithms: the threads are woken, synchronised and put
back to sleep for each product, and on a machine whose cores are busy they wait for each other. Measured on two
busy cores: ``synthesize`` on the Allegro hand (16×16 full coupling) 10.3 s with the default threads against
1.6 s with one; ``batch_stiffness`` on 1000 Allegro grasps 302 ms against 131 ms. The single-grasp path
(``Grasp``, ``grasp_stiffness``: matrices of 6 to ~30 rows) stays below OpenBLAS's threading threshold and runs
the same either way (docs/performance.md §4).

So pingrasp limits the BLAS threads itself, around its expensive entry points only (:func:`single_threaded_blas`
on :func:`pingrasp.batch_stiffness`, :func:`pingrasp.batch_analyze`, :func:`pingrasp.batch_grasp_stiffness`):
the limit is set on entry and the previous thread counts are restored on exit, so the user's own numpy code keeps
its threads, and entering and leaving cost ~10–40 µs (the thread pools are found once per process, then only
``get/set_num_threads`` are called: one get and one set per library on entry, one set on exit), which these
millisecond calls do not notice. The hot single-grasp calls are not
wrapped: a limit there would cost more than it saves. Nested and concurrent calls are counted: the first entrant sets
the limit, the last one out restores it.

Configuration: the environment variable ``PINGRASP_BLAS_THREADS`` (read once, when this module is first imported)
sets the number of threads inside these calls (default 1); ``0`` or ``off`` leaves the BLAS alone.
:func:`blas_threads` is the same limit as a context manager for the user's own code. Without the optional dependency
``threadpoolctl`` every function here is a no-op (``available()`` is False).
"""

from __future__ import annotations

import contextlib
import functools
import importlib
import os
import threading

__all__ = ["available", "blas_thread_counts", "blas_threads", "single_threaded_blas", "entry_point_threads"]


def _configured() -> int | None:
    value = os.environ.get("PINGRASP_BLAS_THREADS", "1").strip().lower()
    if value in ("0", "off", "none", "no", "false", ""):
        return None
    try:
        return max(int(value), 1)
    except ValueError:
        return 1


_LIMIT = _configured()
_lock = threading.Lock()
_state = {"controllers": None, "depth": 0, "saved": None}


def _blas_controllers():
    """The BLAS libraries of numpy and scipy (threadpoolctl's controllers), found once; () without threadpoolctl.

    Both are loaded first (pingrasp computes with both; scipy's is loaded lazily), so that the scan finds them."""
    libs = _state["controllers"]
    if libs is None:
        try:
            from threadpoolctl import ThreadpoolController
        except ImportError:
            libs = ()
        else:
            for module in ("numpy.linalg", "scipy.linalg"):   # load their BLAS libraries before the scan
                importlib.import_module(module)
            libs = tuple(lib for lib in ThreadpoolController().lib_controllers if lib.user_api == "blas")
        _state["controllers"] = libs
    return libs


def available() -> bool:
    """Whether pingrasp can limit the BLAS threads (``threadpoolctl`` is installed and a BLAS was found)."""
    return bool(_blas_controllers())


def blas_thread_counts() -> list[int]:
    """Current thread counts of the BLAS libraries loaded in the process (empty without ``threadpoolctl``).

    Examples
    --------
    >>> counts = blas_thread_counts()
    >>> all(isinstance(n, int) and n >= 1 for n in counts)
    True
    """
    return [lib.get_num_threads() for lib in _blas_controllers()]


def entry_point_threads() -> int | None:
    """The thread count used inside pingrasp's wrapped entry points (None: not limited)."""
    return _LIMIT


@contextlib.contextmanager
def blas_threads(n: int | None = 1):
    """Limit every loaded BLAS to ``n`` threads inside the ``with`` block (None: no limit), restoring the previous
    counts at the end; nested and concurrent blocks are counted (the outermost sets and restores).

    Examples
    --------
    >>> with blas_threads(1):
    ...     inside = blas_thread_counts()
    >>> all(c == 1 for c in inside)
    True
    """
    libs = _blas_controllers() if n is not None else ()
    if not libs:
        yield
        return
    with _lock:
        if _state["depth"] == 0:
            saved = []
            for lib in libs:
                count = lib.get_num_threads()
                if count != n:
                    lib.set_num_threads(n)
                    saved.append((lib, count))
            _state["saved"] = saved            # only the libraries we changed are put back
        _state["depth"] += 1
    try:
        yield
    finally:
        with _lock:
            _state["depth"] -= 1
            if _state["depth"] == 0:
                for lib, count in _state["saved"]:
                    lib.set_num_threads(count)
                _state["saved"] = None


def single_threaded_blas(fn):
    """Decorator: run ``fn`` with the BLAS limited to :func:`entry_point_threads` threads (module docstring).

    Examples
    --------
    >>> @single_threaded_blas
    ... def work():
    ...     return blas_thread_counts()
    >>> all(c == 1 for c in work()) or entry_point_threads() != 1
    True
    """
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        if _LIMIT is None:
            return fn(*args, **kwargs)
        with blas_threads(_LIMIT):
            return fn(*args, **kwargs)

    return wrapper
