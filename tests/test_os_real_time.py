"""What `hil` and `serve` ask of the OS for real-time work (--rt-priority, --cpus,
--lock-memory): checked before the run, granted or refused with the OS's reason, and reported
as the OS left the process. The claims run in child processes, so this one keeps its scheduling."""

import json
import subprocess
import sys

import pytest

from seacosim.cli import main
from seacosim.orchestration.os_real_time import check, parse_cpus


def test_cpu_lists_read_as_taskset_writes_them():
    assert parse_cpus("0") == {0}
    assert parse_cpus("0,2-3") == {0, 2, 3}
    for bad in ("", "a", "1-", "-1", "0,,1"):
        with pytest.raises(ValueError, match="expected CPU numbers and ranges"):
            parse_cpus(bad)


@pytest.mark.parametrize("priority", [0, 100, -5])
def test_a_priority_outside_fifo_range_is_refused(priority):
    with pytest.raises(ValueError, match=r"--rt-priority must be 1 \.\. 99"):
        check(priority)


CLAIM = """import json, os
from seacosim.orchestration import os_real_time
report = os_real_time.claim(10, {0}, True)
locked = [line for line in open("/proc/self/status") if line.startswith("VmLck")][0].split()[1]
print(json.dumps({"report": report, "fifo": os.sched_getscheduler(0) == os.SCHED_FIFO,
                  "priority": os.sched_getparam(0).sched_priority, "cpus": sorted(os.sched_getaffinity(0)),
                  "locked_kB": int(locked)}))
"""


def test_each_claim_is_reported_as_the_os_left_the_process():
    done = subprocess.run([sys.executable, "-c", CLAIM], capture_output=True, text=True, check=True)
    result = json.loads(done.stdout)
    report = result["report"]
    assert set(report) == {"scheduler", "affinity", "memory_locked"}
    assert report["scheduler"]["granted"] == (result["fifo"] and result["priority"] == 10)
    assert report["affinity"]["granted"] == (result["cpus"] == [0])
    assert report["memory_locked"]["granted"] == (result["locked_kB"] > 0)
    for entry in report.values():  # refused: the OS's reason is said
        assert entry["granted"] or entry["reason"]


@pytest.mark.parametrize(("argv", "message"), [
    (["--rt-priority", "0"], "--rt-priority must be 1 .. 99"),
    (["--cpus", "x"], "--cpus 'x': expected CPU numbers"),
])
def test_bad_real_time_options_of_serve_are_refused_before_serving(fmu_dir, capsys, argv, message):
    assert main(["serve", "medusa_fourier.Controller", "--fmus", str(fmu_dir), *argv]) == 2
    assert message in capsys.readouterr().err
