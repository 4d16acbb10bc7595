"""This machine's floating-point limit, for the batch engine's benchmark: the operations of one
trajectory-step of the homing loop, counted by running the plain-Python path on numbers that
count the numpy operations applied to them, and the peak double-precision rate of this CPU,
measured twice: by independent FMA chains on vectors as wide as the CPU's widest (LLVM IR
compiled by numba's llvmlite for the host CPU), and by the same chains in C (`fma_chains.c`,
compiled here with gcc -march=native). Both are run on every thread at once; the higher is the peak.

numba's own loops cannot serve: LLVM's SLP vectoriser leaves 32-64 scalar chains scalar, and a
loop over an array reaches about 0.37x the C kernel on this CPU (a load and a store per FMA).
"""

import ctypes
import shutil
import subprocess
import tempfile
import threading
import time
from collections import Counter
from pathlib import Path

import numpy as np

from machine import vector_doubles

ARITHMETIC = ("add", "subtract", "multiply", "true_divide", "divide", "sqrt", "reciprocal", "square")
TRANSCENDENTAL = ("sin", "cos", "arctan2", "exp", "log", "tanh", "arctan")


class Counted(np.lib.mixins.NDArrayOperatorsMixin):
    """A float that counts every numpy ufunc (operators included) applied to it."""

    counts = Counter()

    def __init__(self, value):
        self.value = value  # a float, or a bool of a comparison

    def __array_ufunc__(self, ufunc, method, *inputs, **kwargs):
        Counted.counts[ufunc.__name__] += 1
        values = [i.value if isinstance(i, Counted) else i for i in inputs]
        result = getattr(ufunc, method)(*values, **kwargs)
        return tuple(Counted(r) for r in result) if isinstance(result, tuple) else Counted(result)

    def __float__(self):
        return self.value

    def __bool__(self):
        return bool(self.value)

    def __int__(self):
        return int(self.value)

    def __index__(self):
        return int(self.value)


def operations_per_step(simulate, ic, coeffs, setup, *args):
    """{ufunc name: count} of one loop step: the counts of a 2-step run minus those of a 1-step run."""
    runs = []
    for n in (1, 2):
        Counted.counts = Counter()
        simulate(tuple(Counted(v) for v in ic), coeffs, setup._replace(n_steps=n), *args)
        runs.append(Counted.counts)
    return runs[1] - runs[0]


class Kernel:
    """A compiled FMA-chains kernel: kernel(n) runs n rounds of `chains` FMAs on vectors of
    `lanes` doubles (2 flop per lane each). `keep` (the JIT engine or the library) owns the code
    the function pointer points into, so the pointer is called only through this object."""

    def __init__(self, name, fn, lanes, chains, keep):
        self.name, self._fn, self.lanes, self.chains, self._keep = name, fn, lanes, chains, keep

    def __call__(self, n):
        return self._fn(n)

    def flops(self, n):
        return 2 * self.lanes * self.chains * n


def llvm_kernel(lanes, chains):
    """The chains as LLVM IR, compiled by llvmlite for the host CPU and its features."""
    import llvmlite.binding as llvm

    llvm.initialize()
    llvm.initialize_native_target()
    llvm.initialize_native_asmprinter()
    v = f"<{lanes} x double>"

    def splat(x):
        return "<" + ", ".join([f"double {x}"] * lanes) + ">"

    fma = f"@llvm.fma.v{lanes}f64"
    lines = [f"declare {v} {fma}({v}, {v}, {v})", "define double @chains(i64 %n) {", "entry:",
             "  br label %loop", "loop:", "  %i = phi i64 [0, %entry], [%i1, %loop]"]
    lines += [f"  %a{k} = phi {v} [{splat(f'{1.0 + k:e}')}, %entry], [%b{k}, %loop]" for k in range(chains)]
    # 0.9999999 and 1e-9 as the exact doubles LLVM wants
    m, c = (f"0x{np.float64(x).view(np.uint64):016X}" for x in (0.9999999, 1e-9))
    lines += [f"  %b{k} = call {v} {fma}({v} %a{k}, {v} {splat(m)}, {v} {splat(c)})" for k in range(chains)]
    lines += ["  %i1 = add i64 %i, 1", "  %done = icmp eq i64 %i1, %n", "  br i1 %done, label %exit, label %loop", "exit:"]
    total = "%b0"
    for k in range(1, chains):  # summed, so that no chain is dead code
        lines.append(f"  %s{k} = fadd {v} {total}, %b{k}")
        total = f"%s{k}"
    lines += [f"  %r = extractelement {v} {total}, i32 0", "  ret double %r", "}"]
    module = llvm.parse_assembly("\n".join(lines))
    module.verify()
    # the engine owns (and frees) its target machine: one of each per kernel
    machine = llvm.Target.from_default_triple().create_target_machine(
        cpu=llvm.get_host_cpu_name(), features=llvm.get_host_cpu_features().flatten(), opt=3
    )
    engine = llvm.create_mcjit_compiler(module, machine)
    engine.finalize_object()
    fn = ctypes.CFUNCTYPE(ctypes.c_double, ctypes.c_long)(engine.get_function_address("chains"))
    return Kernel(f"LLVM <{lanes} x double> x {chains}", fn, lanes, chains, engine)


def c_kernel(lanes, chains, folder):
    """`fma_chains.c` compiled with gcc -O2 -march=native, or None where there is no gcc."""
    gcc = shutil.which("gcc")
    if gcc is None:
        return None
    library = Path(folder) / f"fma_chains_{lanes}x{chains}.so"
    subprocess.run([gcc, "-O2", "-march=native", "-ffp-contract=fast", f"-DVEC={8 * lanes}", f"-DCHAINS={chains}",
                    "-shared", "-fPIC", str(Path(__file__).with_name("fma_chains.c")), "-o", str(library)], check=True)
    dll = ctypes.CDLL(str(library))
    dll.fma_chains.restype, dll.fma_chains.argtypes = ctypes.c_double, [ctypes.c_long]
    return Kernel(f"C gcc -march=native {lanes} doubles x {chains}", dll.fma_chains, lanes, chains, dll)


def rate(kernel, threads, seconds):
    """flop/s of `threads` threads each running the kernel at once (ctypes lets go of the GIL)."""
    n = 10_000
    while True:
        barrier = threading.Barrier(threads + 1)

        def work():
            barrier.wait()
            kernel(n)

        workers = [threading.Thread(target=work) for _ in range(threads)]
        for w in workers:
            w.start()
        barrier.wait()
        t0 = time.perf_counter()
        for w in workers:
            w.join()
        dt = time.perf_counter() - t0
        if dt > seconds:
            return threads * kernel.flops(n) / dt
        n *= 4


def chain_counts(lanes):
    """Enough independent chains to cover the FMA latency on two pipes, within the registers
    (16 vector registers below AVX-512, 32 with it) less the two constants."""
    return (8, 10, 12, 14) if lanes < 8 else (8, 12, 16, 20, 24, 28)


def peak_flops(threads, seconds=0.3, repeats=3):
    """[(kernel name, one-thread flop/s, all-threads flop/s)] for the LLVM and C kernels, each at
    its best number of chains and best of `repeats`."""
    lanes = vector_doubles()
    results = []
    with tempfile.TemporaryDirectory() as folder:
        for make in (llvm_kernel, lambda lanes, chains: c_kernel(lanes, chains, folder)):
            best = None
            for chains in chain_counts(lanes):
                kernel = make(lanes, chains)
                if kernel is None:
                    break
                one = max(rate(kernel, 1, seconds) for _ in range(repeats))
                if best is None or one > best[1]:
                    best = (kernel, one)
            if best is not None:
                kernel, one = best
                results.append((kernel.name, one, max(rate(kernel, threads, seconds) for _ in range(repeats))))
    return results
