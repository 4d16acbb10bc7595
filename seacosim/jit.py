"""Let numba compile the model functions without making numba a run-time need.

A model function marked ``@jitable`` stays a plain Python function (the FMUs and the
reference path call it as such, with floats or numpy arrays); when numba is installed
it is also registered so that jitted code calling it compiles it inline. This is how
the batch engine reuses each equation instead of writing it a second time.

Before numba is imported, Intel's SVML (PyPI's icc_rt, installed in the
environment's lib/) is loaded where present: numba then vectorises sin and cos across
trajectories instead of calling the scalar libm once per lane.
"""

import ctypes
import sys
from pathlib import Path


def _load_svml():
    lib = Path(sys.prefix) / "lib"
    try:
        for name in ("libintlc.so.5", "libsvml.so"):  # libsvml needs libintlc
            ctypes.CDLL(str(lib / name), mode=ctypes.RTLD_GLOBAL)
    except OSError:  # not installed or not this platform: numba works without it
        pass


if "numba" not in sys.modules:
    _load_svml()

try:
    from numba.extending import register_jitable

    def jitable(fn):
        # inlined at numba IR level so that LLVM sees one loop body and hoists the
        # parameter-only terms out of it
        return register_jitable(inline="always")(fn)

except ImportError:  # an FMU host without numba: the functions run as plain Python

    def jitable(fn):
        return fn


__all__ = ["jitable"]
