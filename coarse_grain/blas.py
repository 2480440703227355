# SPDX-License-Identifier: GPL-2.0-or-later
"""Pin the BLAS (OpenBLAS) used by numpy to one thread around the kernel products.

The matrix products of coarse_grain.kernel give last-bit different sums with a different
number of BLAS threads; MPI ranks and a serial run may get different thread counts, so the
kernel runs with one BLAS thread to make serial and parallel results bitwise identical (the
MPI ranks are the parallelism).  Found like threadpoolctl does: the OpenBLAS library that
this process has loaded, through its own set/get_num_threads entry points; if none is
found (another BLAS) nothing is changed.
"""
from __future__ import annotations

import contextlib
import ctypes

_API = None


def _openblas():
    global _API
    if _API is not None:
        return _API or None
    import numpy  # noqa: F401  (loads the BLAS)

    _API = False
    try:
        with open("/proc/self/maps") as fh:
            paths = {line.split()[-1] for line in fh if "openblas" in line.lower() and "/" in line}
    except OSError:
        return None
    for path in sorted(paths):
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for prefix in ("scipy_openblas", "openblas"):
            for suffix in ("64_", ""):
                get = getattr(lib, f"{prefix}_get_num_threads{suffix}", None)
                put = getattr(lib, f"{prefix}_set_num_threads{suffix}", None)
                if get is not None and put is not None:
                    get.restype = ctypes.c_int
                    put.argtypes = [ctypes.c_int]
                    _API = (get, put)
                    return _API
    return None


@contextlib.contextmanager
def single_thread():
    """Run the body with one BLAS thread (restored afterwards)."""
    api = _openblas()
    if api is None:
        yield
        return
    get, put = api
    old = get()
    put(1)
    try:
        yield
    finally:
        put(old)


def num_threads() -> int | None:
    api = _openblas()
    return api[0]() if api else None
