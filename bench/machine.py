"""What machine a benchmark ran on, for the line it prints first: the CPU, its widest vector
instructions, the cores and the software."""

import os
import platform

# the widest first: what a compiler targeting this CPU (numba's default, gcc -march=native) may use
VECTOR_ISAS = (("avx512f", "AVX-512"), ("avx2", "AVX2"), ("avx", "AVX"), ("sse4_2", "SSE4.2"), ("asimd", "NEON"))


def cpuinfo():
    """The first processor's /proc/cpuinfo fields ({} where there is none)."""
    fields = {}
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if not line.strip():
                    break
                key, _, value = line.partition(":")
                fields[key.strip()] = value.strip()
    except OSError:
        pass
    return fields


def vector_isa(flags=None):
    """'AVX2 + FMA', 'AVX-512 + FMA', ...: the widest vector extension the CPU reports."""
    flags = set((cpuinfo().get("flags") or cpuinfo().get("Features", "")).split()) if flags is None else flags
    widest = next((name for flag, name in VECTOR_ISAS if flag in flags), "scalar")
    return widest + (" + FMA" if "fma" in flags else "")


def vector_doubles(flags=None):
    """Doubles per vector register of the widest extension (8 for AVX-512, 4 for AVX/AVX2, 2 else)."""
    isa = vector_isa(flags)
    return 8 if isa.startswith("AVX-512") else 4 if isa.startswith("AVX") else 2


def describe():
    info = cpuinfo()
    cpu = info.get("model name") or platform.processor() or platform.machine()
    if "cpu family" in info:
        cpu += f" (family {info['cpu family']} model {info.get('model', '?')})"
    return (f"{cpu}, {vector_isa()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
            f"{platform.system()} {platform.release()}")
