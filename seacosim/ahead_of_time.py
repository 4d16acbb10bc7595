"""Compiled code an FMU carries, so that no host waits for numba to compile inside it.

At `seacosim build`, numba's ahead-of-time compiler (numba.pycc) turns a component's kernel (the
same model functions the JIT compiles) into a CPython extension module for one x86-64
micro-architecture level (psABI's x86-64-v2 / v3 / v4; v3, AVX2 and FMA, by default), which the
build puts in the FMU's bundle under compiled/, beside a JSON file naming the level and the CPU
flags it needs. The module needs numpy, not numba, at run time. Inside the FMU, `load` gives the
module when this CPU has those flags and this Python can import it; else None with a note in
every instance's log (`fmu_runtime.note`), and the component takes its numpy path.

Inside an FMU numba is never imported (`jit.numba_enabled`): the carried module or numpy.
"""

import hashlib
import importlib.util
import json
import os
import sys
import sysconfig
import tempfile
import warnings
from pathlib import Path

from seacosim import fmu_runtime, jit

FOLDER = "compiled"  # in the bundle, beside this module
_V2 = ("cx16", "lahf_lm", "popcnt", "sse4_1", "sse4_2", "ssse3")
_V3 = _V2 + ("avx", "avx2", "bmi1", "bmi2", "f16c", "fma", "abm", "movbe", "xsave")
# the CPU flags (as /proc/cpuinfo names them) of each level: what code compiled for it may use
LEVELS = {"x86-64": (), "x86-64-v2": _V2, "x86-64-v3": _V3,
          "x86-64-v4": _V3 + ("avx512f", "avx512bw", "avx512cd", "avx512dq", "avx512vl")}
DEFAULT_LEVEL = "x86-64-v3"
TYPICAL_S = 120  # a kernel's compile, on a 2-core machine, until one on this machine took its own time


def cpu_flags(cpuinfo="/proc/cpuinfo"):
    """This CPU's flags."""
    try:
        with open(cpuinfo, encoding="ascii", errors="replace") as f:
            for line in f:
                if line.startswith("flags"):
                    return set(line.partition(":")[2].split())
    except OSError:
        pass
    return set()


def load(tag, flags=None):
    """The carried module `tag` of this bundle, or None (not carried, or not usable here: noted)."""
    folder = Path(__file__).with_name(FOLDER)
    described = folder / f"{tag}.json"
    if not described.is_file():
        return None
    target = json.loads(described.read_text())
    lacking = sorted(set(target["flags"]) - (cpu_flags() if flags is None else flags))
    library = folder / f"{tag}{sysconfig.get_config_var('EXT_SUFFIX')}"
    why = (f"this CPU lacks {', '.join(lacking)} of {target['level']}" if lacking else
           None if library.is_file() else f"it is built for {target['ext_suffix']}, not this Python's "
           f"{sysconfig.get_config_var('EXT_SUFFIX')}")
    if why is None:
        name = f"{__package__}.{FOLDER}.{tag}"
        spec = importlib.util.spec_from_file_location(name, library)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module
    fmu_runtime.note("warning", f"the FMU's compiled {target['what']} is not used ({why}): it runs in numpy, "
                                f"{target['numpy_slowdown']} slower")
    return None


_COMPILED = {}  # key: {file name: bytes}, what this process compiled


def compile_kernel(tag, *, exports, what, numpy_slowdown, digest, level=DEFAULT_LEVEL, cache=None):
    """{file name: bytes} of the extension module `tag` exporting `exports` ({name: (python
    function, numba signature)}) for `level`, and its description, for the bundle's compiled/.
    `digest` names the sources; with it, numba's version and this Python's ABI, a build reuses
    what it compiled before into the folder `cache` (the build's own output: a rebuild, and the
    other FMI version's build, compile nothing)."""
    import numba

    suffix = sysconfig.get_config_var("EXT_SUFFIX")
    key = hashlib.sha256(f"{digest} {level} {numba.__version__} {suffix}".encode()).hexdigest()[:16]
    files = {f"{tag}{suffix}": f"{tag}-{key}{suffix}", f"{tag}.json": f"{tag}-{key}.json"}
    if key in _COMPILED:
        built = _COMPILED[key]
    elif cache is not None and all((Path(cache) / kept).is_file() for kept in files.values()):
        built = {name: (Path(cache) / kept).read_bytes() for name, kept in files.items()}
    else:
        built = _COMPILED[key] = _compile(tag, exports, level, {
            "what": what, "level": level, "flags": list(LEVELS[level]), "ext_suffix": suffix,
            "numpy_slowdown": numpy_slowdown, "python": sys.version.split()[0], "sources": digest})
    if cache is not None and not all((Path(cache) / kept).is_file() for kept in files.values()):
        Path(cache).mkdir(parents=True, exist_ok=True)
        for name, kept in files.items():
            staged = Path(cache) / f"{kept}.{os.getpid()}.tmp"
            staged.write_bytes(built[name])
            os.replace(staged, Path(cache) / kept)  # whole, even with two builds racing
    return built


def _compile(tag, exports, level, description):
    """{file name: bytes} of the module and its description."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # numba.pycc's pending deprecation
        from numba.pycc import CC
    with tempfile.TemporaryDirectory(prefix=f"aot_{tag}_") as tmp:
        cc = CC(tag)
        cc.output_dir = tmp
        cc.target_cpu = level
        cc.verbose = False
        for name, (function, signature) in exports.items():
            cc.export(name, signature)(function)
        with warnings.catch_warnings(), jit.compiling(f"the {description['what']} ahead of time for {level}",
                                                      TYPICAL_S):
            warnings.simplefilter("ignore")
            cc.compile()
        suffix = description["ext_suffix"]
        return {f"{tag}{suffix}": (Path(tmp) / f"{tag}{suffix}").read_bytes(),
                f"{tag}.json": json.dumps(description, indent=1).encode()}


__all__ = ["DEFAULT_LEVEL", "LEVELS", "compile_kernel", "cpu_flags", "load"]
