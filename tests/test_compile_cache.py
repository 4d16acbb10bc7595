"""Compile once: the batch engine and the MPC prediction are read back from numba's on-disk
cache by a later process, and a changed model source is a new cache entry, never a stale one."""

import json
import os
import subprocess
import sys

import pytest

from seacosim.jit import cached_kernel_module

STATS = """
import json
{setup}
print(json.dumps({{"hits": sum(k.stats.cache_hits.values()), "misses": sum(k.stats.cache_misses.values())}}))
"""
BATCH = ("from seacosim.orchestration.homing.batch import compiled_kernel, simulate_batch\n"
         "simulate_batch('switching', [70.26, 70.26, 5.14, 0, 0, 0], [20.0, 10.0, 0.5])\n"
         "k = compiled_kernel('switching', 1)")
MPC = ("import numpy as np\nfrom seacosim.controllers.mpc_homing import model\n"
       "model.plan(np.array([70.26, 70.26, 5.14, 0, 0, 0]), model.MpcSettings())\nk = model._GRADIENT")


def _stats(setup):
    done = subprocess.run([sys.executable, "-c", STATS.format(setup=setup)], capture_output=True, text=True,
                          env=dict(os.environ, PYTHONWARNINGS="ignore"), check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.slow
def test_a_second_process_reads_the_compiled_kernels_from_the_cache():
    for setup in (BATCH, MPC):
        _stats(setup)  # compiles, or already finds the cache of an earlier run
        second = _stats(setup)
        assert second["misses"] == 0 and second["hits"] >= 1, (setup, second)


def test_a_changed_model_source_is_a_new_cache_entry(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    template = tmp_path / "template.py"
    template.write_text("@numba.njit(cache=True)\ndef twice(x):\n    return 2 * law(x)\n")
    model = tmp_path / "model.py"
    import numba

    law = numba.njit(lambda x: x + 1)
    model.write_text("version 1")
    first = cached_kernel_module(template, "unit", {"numba": numba, "law": law}, [model])
    assert first.twice(1.0) == 4.0
    model.write_text("version 2")  # the model file changed: another module file, compiled afresh
    second = cached_kernel_module(template, "unit", {"numba": numba, "law": law}, [model])
    assert second.__name__ != first.__name__
    assert sorted(p.name for p in (tmp_path / "cache" / "seacosim" / "numba").glob("seacosim_kernel_unit_*.py")) \
        == sorted([f"{first.__name__}.py", f"{second.__name__}.py"])
