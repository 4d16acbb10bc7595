"""The benchmarks in bench/ still import against the package (their figures are in the README;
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
