"""Test session set-up: one BLAS thread.

The synthesis and the oracle solve many small dense systems; multi-threaded OpenBLAS makes those much slower
and erratic on a loaded 2-core machine (measured: 70 ms instead of 1 ms for a 136×136 solve). It must be set
before numpy is first imported, which is why it lives here and not in a fixture."""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
