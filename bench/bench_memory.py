"""Memory of `seacosim run medusa_fourier` against the length of the run: the process's
resident memory when the command has finished (its results written), for 1e3, 1e4, 1e5 and
2e5 steps, each a fresh process, side by side in one run. Growth is taken from 1e4 steps on:
what the process settles to (allocator pools, the result CSV's pending rows, at most
`observers.FLUSH_CHARACTERS` of text) is reached by then. Anonymous memory (the heap: what a run
would grow) and file-backed memory (the row spool's map, `observers.RowSpool`, paged in as the
summary reads it, and dropped by the OS under pressure) are told apart (/proc/self/status).
The peak (VmHWM) counts the spool's pages while the summary reads them. Issue target:
anonymous growth at most 1 MB per 1e5 steps."""

import json
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from machine import describe  # noqa: E402

STEPS = (1_000, 10_000, 100_000, 200_000)
H = 0.1
# the command in-process, with /proc/self/status read after it returns
PROBE = """import json, sys
from seacosim.cli import main
code = main(sys.argv[1:])
status = dict(line.split(":", 1) for line in open("/proc/self/status") if line.startswith(("Rss", "VmHWM")))
print(json.dumps({k: int(v.split()[0]) for k, v in status.items()}), file=sys.stderr)
sys.exit(code)
"""


def memory(steps, fmus, folder):
    """({status field: kB}, the number of result columns) of one run."""
    csv = Path(folder) / f"run_{steps}.csv"
    done = subprocess.run(
        [sys.executable, "-c", PROBE, "run", "medusa_fourier", "--fmus", str(fmus), "--stop-time", str(steps * H),
         "--output", str(csv), "--json"], capture_output=True, text=True, check=True)
    with open(csv) as f:
        columns = len(f.readline().split(","))
    return json.loads(done.stderr.strip().splitlines()[-1]), columns


def main(fmus=Path("build/fmus")):
    print(f"machine: {describe()}")
    print("seacosim run medusa_fourier, resident memory after the command (MB):")
    print(f"  {'steps':>8s} {'anonymous':>10s} {'file-backed':>12s} {'peak (VmHWM)':>13s}")
    with tempfile.TemporaryDirectory() as folder:
        results = {steps: memory(steps, fmus, folder) for steps in STEPS}
    columns = results[STEPS[-1]][1]
    results = {steps: kb for steps, (kb, _) in results.items()}
    for steps, kb in results.items():
        print(f"  {steps:8d} {kb['RssAnon'] / 1024:10.1f} {kb['RssFile'] / 1024:12.1f} {kb['VmHWM'] / 1024:13.1f}")
    first, last = results[STEPS[1]], results[STEPS[-1]]
    per_1e5 = 1e5 / (STEPS[-1] - STEPS[1]) / 1024
    print(f"  growth per 1e5 steps: anonymous {(last['RssAnon'] - first['RssAnon']) * per_1e5:.2f} MB (target <= 1), "
          f"file-backed {(last['RssFile'] - first['RssFile']) * per_1e5:.2f} MB, peak "
          f"{(last['VmHWM'] - first['VmHWM']) * per_1e5:.2f} MB; the row spool of {columns} columns is "
          f"{columns * 8 * 1e5 / 2**20:.2f} MB per 1e5 steps, mapped and read once for the summary (file-backed "
          "pages the OS may drop), then unmapped")


if __name__ == "__main__":
    main()
