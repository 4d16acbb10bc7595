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
