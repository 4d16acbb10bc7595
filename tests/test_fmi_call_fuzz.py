"""Every FMU through 3000 seeded random FMI calls (fmi_call_fuzz.py, in a subprocess): values out
of range, NaN and inf, wrong value references, steps of any size, states saved, restored,
damaged and freed, resets and calls out of order. Nothing may crash or answer Fatal, no OK
read may give a non-finite output, and the instance runs again after a reset. The controllers
that solve an optimisation each step (MpcHoming, TortugaSteering) get as many calls as the rest."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from seacosim.components import COMPONENTS

HERE = Path(__file__).resolve().parent
CALLS = 3000
SEED = 2026
pytestmark = pytest.mark.slow


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("name", list(COMPONENTS))
def test_random_fmi_calls_never_crash_and_the_instance_recovers(name, fmi, fmus, fmus3):
    fmu = (fmus if fmi == 2 else fmus3)[name]
    done = subprocess.run([sys.executable, str(HERE / "fmi_call_fuzz.py"), str(fmu), str(SEED), str(CALLS)],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    result = json.loads(done.stdout.strip().splitlines()[-1])
    assert result["broken"] == []
    assert result["calls"] == CALLS
    steps = {k.split()[1]: v for k, v in result["counts"].items() if k.startswith("doStep ")}
    assert steps.get("OK", 0) >= 200 and steps.get("Error", 0) > 0  # deep runs, and refusals on the way
