"""Let numba compile the model functions without making numba a run-time need.

A model function marked ``@jitable`` stays a plain Python function (the FMUs and the
plain-Python path call it as such, with floats or numpy arrays). Code that compiles
(the batch engine, the LUT search, the MPC prediction) calls ``numba_enabled()`` first:
that imports numba and registers every marked function, so jitted code calling one
compiles it inline. Nothing else imports numba. Inside an FMU numba is never imported, even
where the host has it: no host waits for a compile (an FMU carries its compiled kernels,
`ahead_of_time.py`, or runs numpy).

Before numba is imported, Intel's SVML (PyPI's icc_rt, installed in the environment's
lib/) is loaded where present: numba then vectorises sin and cos across trajectories
instead of calling the scalar libm once per lane.
"""

import ctypes
import hashlib
import importlib.util
import os
import sys
from pathlib import Path

from seacosim import cache_trust, fmu_runtime, progress

_MARKED = []
_REGISTER = []  # numba's register_jitable once enabled
_DESCRIBED = {}  # module name: (what its compile is called, seconds it typically takes), for `progress.compiling`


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


def _prefer_full_vectors():
    """On an AVX-512 CPU, let LLVM use 512-bit vectors: its tuning for these CPUs prefers 256-bit
    ones (prefer-256-bit), and the batch engine then runs 1.1 - 1.8x slower (bench_batch_engine,
    same results bit for bit). Numba reads the CPU name and features once, at import; a user's
    NUMBA_CPU_NAME or NUMBA_CPU_FEATURES is left alone."""
    if "NUMBA_CPU_NAME" in os.environ or "NUMBA_CPU_FEATURES" in os.environ:
        return
    import llvmlite.binding as llvm

    llvm.initialize_native_target()
    features = llvm.get_host_cpu_features().flatten()
    if "+avx512f" in features.split(","):
        os.environ["NUMBA_CPU_NAME"] = llvm.get_host_cpu_name()
        os.environ["NUMBA_CPU_FEATURES"] = features + ",-prefer-256-bit"


def cache_dir():
    """Where the generated kernel modules live (never inside the package): ~/.cache/seacosim/numba
    (under XDG_CACHE_HOME), if it may be trusted (`cache_trust`), else a private folder."""
    return _trusted(Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "seacosim" / "numba")


def _trusted(folder):
    """`cache_trust.trusted_folder`, checked once per folder and process."""
    if str(folder) not in _CACHE:
        _CACHE[str(folder)] = cache_trust.trusted_folder(folder)
    return _CACHE[str(folder)]


_CACHE = {}


def numba_enabled():
    """Import numba (SVML first) and register every marked function; returns the numba module.
    Raises ImportError when numba is not installed, and inside an FMU."""
    if fmu_runtime.inside_fmu():
        raise ImportError("numba is not used inside an FMU")
    if not _REGISTER:
        if "numba" not in sys.modules:
            _load_svml()
            _prefer_full_vectors()
            # numba caches beside the source by default: inside an installed package; keep it out,
            # and out of a folder another user can write to
            os.environ["NUMBA_CACHE_DIR"] = str(_trusted(os.environ.get("NUMBA_CACHE_DIR") or cache_dir()))
        from numba.extending import register_jitable

        cache_trust.tolerate_damaged_entries()
        _announce_compiles()

        _REGISTER.append(register_jitable)
        for fn in _MARKED:
            _register(fn)
    import numba

    return numba


def describe_compiles(module, what, typical_s):
    """Name the compile of module `module`'s functions, as `progress.compiling` announces it."""
    _DESCRIBED[module] = (what, typical_s)


def compiling(what, typical_s):
    """`progress.compiling`, its records beside numba's cache (of this user, `cache_trust`)."""
    from numba.core import config

    return progress.compiling(what, typical_s, config.CACHE_DIR or cache_dir())


def _announce_compiles():
    """Before numba compiles a function it found in no cache, one line saying what compiles and
    about how long (`progress.compiling`); what it compiles inside that one is part of it."""
    from numba.core import event

    class Announce(event.Listener):
        def __init__(self):
            self.waits = []  # one per compile under way, the outermost first

        def on_start(self, ev):
            function = ev.data["dispatcher"].py_func
            what, typical_s = _DESCRIBED.get(function.__module__, (f"{function.__qualname__} with numba", None))
            self.waits.append(compiling(what, typical_s))
            self.waits[-1].__enter__()

        def on_end(self, ev):
            self.waits.pop().__exit__(None, None, None)

    event.register("numba:compile", Announce())


def source_files(*functions):
    """The files of the modules that define `functions`, sorted: what a cached kernel that
    inlines them depends on (`cached_kernel_module`'s sources)."""
    return sorted({Path(sys.modules[fn.__module__].__file__) for fn in functions})


def cached_kernel_module(template, tag, namespace, sources, what=None, typical_s=None):
    """Import a copy of the module file `template` whose njit(cache=True) functions see
    `namespace` as globals, so that numba's on-disk cache hits in every later process.

    Why a copy: numba cannot cache a closure (its cache key pickles the closed-over
    dispatchers, which differ in every process), and the kernels are built per law and per
    number of sub-steps. A module-level function of a file can be cached; each (tag) gets its
    own file in `cache_dir()`, named by a hash of the template, of `sources` (the files of the
    model functions it inlines: numba watches only the cached function's own file), of the
    package's name and of the numba and Python versions, so a changed model compiles afresh and
    never reads a stale entry. `what` and `typical_s`: how its compile is announced
    (`describe_compiles`).
    """
    import numba

    digest = hashlib.sha256()
    for path in (template, *sources):
        digest.update(Path(path).read_bytes())
    # the package too: an FMU bundles the models under a package name of its own, and numba's
    # cache index names the argument types (NamedTuple classes) by their module
    digest.update(f"{tag} {__name__.partition('.')[0]} {numba.__version__} {sys.version}".encode())
    name = f"seacosim_kernel_{tag}_{digest.hexdigest()[:16]}"
    describe_compiles(name, what or f"the {tag} kernel", typical_s)
    path = cache_dir() / f"{name}.py"
    if not path.is_file():
        path.parent.mkdir(parents=True, exist_ok=True)
        staged = path.with_suffix(f".{os.getpid()}.tmp")
        staged.write_bytes(Path(template).read_bytes())
        os.replace(staged, path)  # whole, even with two processes racing
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    module.__dict__.update(namespace)
    # numba names a function's module through sys.modules (else '<dynamic>', never cached) and
    # imports it by that name when it reads the cache back
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


__all__ = ["cache_dir", "cached_kernel_module", "compiling", "describe_compiles", "jitable", "numba_enabled", "source_files"]
