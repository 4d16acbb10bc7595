"""Progress on stderr (`seacosim.progress`): on a terminal a co-simulation shows its simulated
time and a compile says what compiles before the wait, in that order; a pipe or --json gets
none of it."""

import fcntl
import io
import os
import struct
import subprocess
import sys
import termios
import threading
import time

import pytest

from seacosim import progress

COSIM = ("MedusaPlant", "FourierHoming", "ThrusterPower")  # medusa_fourier's FMUs
BAR = "co-simulating medusa_fourier"
KERNEL = """
import sys
from pathlib import Path
from seacosim.jit import cached_kernel_module, numba_enabled
numba = numba_enabled()
template = Path(sys.argv[1])
kernel = cached_kernel_module(template, "progress_test", {"numba": numba}, [], what="the test kernel", typical_s=7)
print("calling", file=sys.stderr, flush=True)
kernel.twice(1.0)
print("called", file=sys.stderr, flush=True)
"""


@pytest.fixture(scope="module")
def fmu_folder(tmp_path_factory):
    from seacosim.fmu_build import build_fmu

    folder = tmp_path_factory.mktemp("fmus")
    for name in COSIM:
        build_fmu(name, output=folder)
    return folder


def on_terminal(argv, env=None):
    """(stdout, stderr) of a command whose stderr is a pseudo-terminal of 120 columns (tqdm draws
    nothing on one without a size) and stdout a pipe."""
    leader, follower = os.openpty()
    fcntl.ioctl(follower, termios.TIOCSWINSZ, struct.pack("HHHH", 40, 120, 0, 0))
    done = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=follower, env=env)
    os.close(follower)
    chunks = []

    def read():
        while True:
            try:
                data = os.read(leader, 65536)
            except OSError:  # the command closed its end
                return
            if not data:
                return
            chunks.append(data)

    reader = threading.Thread(target=read)
    reader.start()
    stdout = done.stdout.read()
    done.wait()
    reader.join()
    os.close(leader)
    assert done.returncode == 0, b"".join(chunks)
    return stdout.decode(), b"".join(chunks).decode()


def run_command(fmu_folder, *options):
    return [sys.executable, "-m", "seacosim.cli", "run", "medusa_fourier", "--stop-time", "20", "--fmus",
            str(fmu_folder), *options]


def test_a_cosimulation_on_a_terminal_shows_its_simulated_time(fmu_folder):
    stdout, stderr = on_terminal(run_command(fmu_folder))
    assert f"{BAR}:   0%" in stderr and "t = 0.0 of 20 s simulated" in stderr
    assert "J_ISE" in stdout and BAR not in stdout


def test_no_progress_into_a_pipe_nor_with_json(fmu_folder):
    piped = subprocess.run(run_command(fmu_folder), capture_output=True, text=True, check=True)
    assert "J_ISE" in piped.stdout
    assert BAR not in piped.stderr and "%|" not in piped.stderr
    stdout, stderr = on_terminal(run_command(fmu_folder, "--json"))
    assert stdout.startswith('{"J_ISE"') and BAR not in stderr and "%|" not in stderr


def test_a_compile_is_announced_before_the_wait_then_timed_on_this_machine(tmp_path):
    template = tmp_path / "template.py"
    template.write_text("@numba.njit(cache=True)\ndef twice(x):\n    return 2 * x\n")
    env = dict(os.environ, XDG_CACHE_HOME=str(tmp_path / "cache"), PYTHONWARNINGS="ignore")
    env.pop("NUMBA_CACHE_DIR", None)
    script = [sys.executable, "-c", KERNEL, str(template)]
    cache = tmp_path / "cache" / "seacosim" / "numba"

    _, first = on_terminal(script, env)
    said = "seacosim: compiling the test kernel (typically about 7 s; later runs reuse it) ..."
    assert said in first and first.index("calling") < first.index(said) < first.index("called")
    assert "the test kernel" in (cache / progress.RECORDS).read_text()

    _, cached = on_terminal(script, env)  # numba's cache hits: nothing compiles, nothing said
    assert "compiling" not in cached and "called" in cached

    forget_compiled(cache)  # the record of the time kept
    _, again = on_terminal(script, env)
    assert "seacosim: compiling the test kernel (about " in again and " s on this machine; " in again

    forget_compiled(cache)
    piped = subprocess.run(script, capture_output=True, text=True, env=env, check=True)
    assert "compiling" not in piped.stderr and "called" in piped.stderr
    assert list(cache.rglob("*.nb[ic]"))  # it did compile


def forget_compiled(cache):
    """Remove numba's cache entries: the next run compiles."""
    entries = list(cache.rglob("*.nb[ic]"))
    assert entries
    for entry in entries:
        entry.unlink()


class Terminal(io.StringIO):
    def isatty(self):
        return True


def test_a_compile_past_its_estimate_keeps_counting_its_seconds(monkeypatch, tmp_path):
    monkeypatch.setattr(sys, "stderr", Terminal())
    with progress.compiling("the slow thing", 1, tmp_path):
        time.sleep(2.5)
    said = sys.stderr.getvalue()
    assert said.startswith("seacosim: compiling the slow thing (typically about 1 s; later runs reuse it) ...")
    assert "  1 s of about 1 s" in said and "  2 s of about 1 s" in said  # tqdm once dropped the total here
