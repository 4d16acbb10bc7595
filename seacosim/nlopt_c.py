"""NLopt's C library through ctypes, for callbacks that are C functions (numba cfuncs): a whole
solve runs without a call back into Python, where the Python binding pays for two Python calls
per evaluation. The Python package nlopt ships the C API in its extension module (`_nlopt`),
which this loads; algorithm numbers are the Python package's (nlopt.LN_COBYLA, ...), which are
the C enum's."""

import ctypes
import importlib.util
import math
from functools import lru_cache

_P = ctypes.c_void_p


@lru_cache(maxsize=1)
def library():
    """The C API of the installed nlopt package."""
    lib = ctypes.CDLL(importlib.util.find_spec("nlopt._nlopt").origin)
    signatures = {
        "nlopt_create": (_P, [ctypes.c_int, ctypes.c_uint]),
        "nlopt_destroy": (None, [_P]),
        "nlopt_set_min_objective": (ctypes.c_int, [_P, _P, _P]),
        "nlopt_add_inequality_mconstraint": (ctypes.c_int, [_P, ctypes.c_uint, _P, _P, _P]),
        "nlopt_set_lower_bounds": (ctypes.c_int, [_P, _P]),
        "nlopt_set_upper_bounds": (ctypes.c_int, [_P, _P]),
        "nlopt_set_xtol_abs1": (ctypes.c_int, [_P, ctypes.c_double]),
        "nlopt_set_maxeval": (ctypes.c_int, [_P, ctypes.c_int]),
        "nlopt_set_maxtime": (ctypes.c_int, [_P, ctypes.c_double]),
        "nlopt_set_population": (ctypes.c_int, [_P, ctypes.c_uint]),
        "nlopt_srand": (None, [ctypes.c_ulong]),
        "nlopt_optimize": (ctypes.c_int, [_P, _P, ctypes.POINTER(ctypes.c_double)]),
    }
    for name, (result, arguments) in signatures.items():
        function = getattr(lib, name)
        function.restype, function.argtypes = result, arguments
    return lib


def available():
    """Whether the installed nlopt exports its C API (a build without it: the Python binding)."""
    try:
        library()
    except (OSError, AttributeError, ImportError):
        return False
    return True


def minimise(algorithm, x, objective, constraints, tolerances, data, lower, upper, xtol, maxeval, maxtime=None,
             population=None, seed=None):
    """Minimise the C function `objective` (an nlopt_func's address) subject to the vector
    inequality `constraints` (an nlopt_mfunc's, one row per entry of `tolerances`), both given
    the float64 array `data`, from x (float64, updated in place) within [lower, upper];
    returns NLopt's result code (negative: a failure, x as NLopt left it)."""
    lib = library()
    opt = lib.nlopt_create(algorithm, x.size)
    if not opt:
        raise MemoryError("nlopt_create returned NULL")
    try:
        setup = [lib.nlopt_set_min_objective(opt, objective, data.ctypes.data),
                 lib.nlopt_add_inequality_mconstraint(opt, tolerances.size, constraints, data.ctypes.data,
                                                      tolerances.ctypes.data),
                 lib.nlopt_set_lower_bounds(opt, lower.ctypes.data), lib.nlopt_set_upper_bounds(opt, upper.ctypes.data),
                 lib.nlopt_set_xtol_abs1(opt, xtol), lib.nlopt_set_maxeval(opt, maxeval)]
        if maxtime:
            setup.append(lib.nlopt_set_maxtime(opt, maxtime))
        if population:
            setup.append(lib.nlopt_set_population(opt, population))
        if min(setup) < 0:
            raise ValueError(f"NLopt refused the problem's settings (codes {setup})")
        if seed is not None:
            lib.nlopt_srand(seed)
        value = ctypes.c_double(math.nan)
        return lib.nlopt_optimize(opt, x.ctypes.data, ctypes.byref(value))
    finally:
        lib.nlopt_destroy(opt)
