"""This machine's floating-point limit, for the batch engine's benchmark: the operations of one
trajectory-step of the homing loop, counted by running the plain-Python path on numbers that
count the numpy operations applied to them, and the peak double-precision rate of a small FMA
kernel compiled by numba."""

import time
from collections import Counter

import numpy as np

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


def peak_flops(numba, seconds=0.5):
    """(one core, all threads) double-precision flop/s of independent FMA chains, 8 to a vector."""

    @numba.njit(fastmath=True)
    def chains(n):
        acc = np.ones(256)
        for _ in range(n):
            for k in range(256):
                acc[k] = acc[k] * 0.9999999 + 1e-9
        return acc.sum()

    @numba.njit(fastmath=True, parallel=True)
    def all_threads(n, threads):
        total = 0.0
        for t in numba.prange(threads):
            total += chains(n)
        return total

    def rate(fn, *extra):
        n = 1000
        fn(n, *extra)
        while True:
            t0 = time.perf_counter()
            fn(n, *extra)
            dt = time.perf_counter() - t0
            if dt > seconds:
                return 2 * 256 * n * (extra[0] if extra else 1) / dt
            n *= 4

    threads = numba.get_num_threads()
    return rate(chains), rate(all_threads, threads)
