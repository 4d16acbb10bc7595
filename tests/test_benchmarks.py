"""The benchmarks in bench/ still import against the package (their figures are in docs/benchmarks.md;
running them is `make bench`, not a test)."""

import runpy
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parent.parent / "bench"


@pytest.mark.parametrize("script", sorted(p.name for p in BENCH.glob("bench_*.py")))
def test_benchmark_script_imports(script, monkeypatch):
    monkeypatch.syspath_prepend(str(BENCH))
    namespace = runpy.run_path(str(BENCH / script), run_name="benchmark_import_check")
    assert callable(namespace["main"])


@pytest.mark.slow
def test_the_bare_slaves_of_the_fmu_overhead_bench_run_the_same_model(tmp_path, fmu_dir, monkeypatch):
    """bench_thin_fmus compares the project's FMUs with bare pythonfmu slaves of the same model
    calls: stepped through the same FMI calls, both give the same outputs bit for bit."""
    monkeypatch.syspath_prepend(str(BENCH))
    from bench_master import RawLoop
    from bench_thin_fmus import build_bare

    build_bare(tmp_path, fmu_dir)
    outputs = []
    for folder in (fmu_dir, tmp_path):
        loop = RawLoop(folder)
        try:
            loop.steps(200)
            outputs.append([inst.fmu.getReal(inst.output_vrs) for inst in loop.instances])
        finally:
            loop.close()
    guarded, bare = outputs
    assert guarded == bare
    assert guarded[0][:2] != [70.26, 70.26]  # the vehicle moved


def test_the_peak_kernels_compute_every_chain(tmp_path, monkeypatch):
    """bench_batch_engine's peak comes from FMA chains in LLVM IR and in C: both compute
    acc = acc * 0.9999999 + 1e-9 on every chain (none optimised away), the same sum to the bit."""
    monkeypatch.syspath_prepend(str(BENCH))
    from flops import c_kernel, llvm_kernel

    n, chains = 1000, 10
    expected = 0.0
    for k in range(chains):
        acc = 1.0 + k
        for _ in range(n):
            acc = acc * 0.9999999 + 1e-9
        expected += acc
    results = [llvm_kernel(4, chains)(n)]
    c = c_kernel(4, chains, tmp_path)
    if c is not None:
        results.append(c(n))
    assert results[0] == pytest.approx(expected, rel=1e-13)
    assert all(r == results[0] for r in results)


@pytest.mark.parametrize(("flags", "isa", "lanes"), [
    ({"sse4_2", "avx", "avx2", "fma"}, "AVX2 + FMA", 4),
    ({"avx2", "fma", "avx512f"}, "AVX-512 + FMA", 8),
    ({"sse4_2"}, "SSE4.2", 2),
    ({"asimd"}, "NEON", 2),
])
def test_the_machine_line_names_the_widest_vector_extension(flags, isa, lanes, monkeypatch):
    monkeypatch.syspath_prepend(str(BENCH))
    from machine import vector_doubles, vector_isa

    assert vector_isa(flags) == isa
    assert vector_doubles(flags) == lanes
