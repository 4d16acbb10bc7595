"""A host's bugs that FMI forbids must not take the host down: freeing an instance on one thread
while another is inside a call on it, and instance or state pointers this library never handed
out (bytes that look like one of ours, freed states, unmapped addresses). Every FMU, both FMI
versions, each in a subprocess (fmi_misuse.py), so that a crash fails the test."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from seacosim.components import COMPONENTS

HERE = Path(__file__).resolve().parent
ERROR = 3


@pytest.mark.parametrize("fmi", [2, pytest.param(3, marks=pytest.mark.slow)])
@pytest.mark.parametrize("name", list(COMPONENTS))
def test_misuse_is_refused_with_error_never_a_crash(name, fmi, fmus, fmus3):
    fmu = (fmus if fmi == 2 else fmus3)[name]
    done = subprocess.run([sys.executable, str(HERE / "fmi_misuse.py"), str(fmu), str(fmi)], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    results = json.loads(done.stdout.strip().splitlines()[-1])
    race = results["race"]
    assert race["after"] == {str(ERROR): 20 * 50}  # every read after a free: Error
    assert set(race["during"]) <= {"0", str(ERROR)}, race  # before it: OK, or Error if the free came first
    forged = results.pop("forged")
    assert forged.pop("step after all that") == 0  # the instance behind them goes on
    assert set(forged.values()) == {ERROR}, forged
    assert (done.stdout + done.stderr).count("is not a live FMU state of a seacosim FMU") >= 4
