"""Let numba compile the model functions without making numba a run-time need.

A model function marked ``@jitable`` stays a plain Python function (the FMUs and the
plain-Python path call it as such, with floats or numpy arrays). Code that compiles
(the batch engine, the LUT search, the MPC prediction) calls ``numba_enabled()`` first:
that imports numba and registers every marked function, so jitted code calling one
compiles it inline. Nothing else imports numba, so an FMU whose host has numba installed
does not pay for importing it (0.13 s -> 0.5 s per first instantiation).

Before numba is imported, Intel's SVML (PyPI's icc_rt, installed in the environment's
lib/) is loaded where present: numba then vectorises sin and cos across trajectories
instead of calling the scalar libm once per lane.
"""

import ctypes
import os
import sys
from pathlib import Path

_MARKED = []
_REGISTER = []  # numba's register_jitable once enabled


def _load_svml():
    lib = Path(sys.prefix) / "lib"
    try:
        for name in ("libintlc.so.5", "libsvml.so"):  # libsvml needs libintlc
            ctypes.CDLL(str(lib / name), mode=ctypes.RTLD_GLOBAL)
    except OSError:  # not installed or not this platform: numba works without it
        pass


def _register(fn):
    # inlined at numba IR level so that LLVM sees one loop body and hoists the
    # parameter-only terms out of it
    _REGISTER[0](inline="always")(fn)


def jitable(fn):
    """Mark a model function as compilable by numba; it is returned unchanged."""
    _MARKED.append(fn)
    if _REGISTER:
        _register(fn)
    return fn


def numba_enabled():
    """Import numba (SVML first) and register every marked function; returns the numba module.
    Raises ImportError when numba is not installed."""
    if not _REGISTER:
        if "numba" not in sys.modules:
            _load_svml()
            # numba caches beside the source by default: inside an installed package; keep it out
            cache = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "seacosim" / "numba"
            os.environ.setdefault("NUMBA_CACHE_DIR", str(cache))
        from numba.extending import register_jitable

        _REGISTER.append(register_jitable)
        for fn in _MARKED:
            _register(fn)
    import numba

    return numba


__all__ = ["jitable", "numba_enabled"]
