"""Self-contained FMUs against ordinary ones, side by side in one run: each FMU's size (zipped
and extracted) and the seconds from fmi2Instantiate to the end of the first fmi2DoStep in a
fresh C host (tests/c_host/fmu_host.c run), the ordinary build loading the build's libpython and
its environment's packages, the self-contained one its own interpreter in a sandbox that hides
every Python of the machine (tests/sandbox.py; root and util-linux's unshare). Median of three
fresh processes each. MpcHoming plans its first 60 s window in that first step, from x = -200 m,
y = 150 m."""

import statistics
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests"))
import sandbox  # noqa: E402
from machine import describe  # noqa: E402

from seacosim.components import COMPONENTS  # noqa: E402
from seacosim.fmu_build import build_fmu  # noqa: E402
from fmpy import read_model_description  # noqa: E402

START = {"MpcHoming": {"x": -200.0, "y": 150.0}}


def first_step(host, fmu, folder, hidden):
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(folder)
    model = read_model_description(str(fmu))
    refs = {v.name: v.valueReference for v in model.modelVariables}
    start = START.get(model.modelName, {})
    argv = [host, "run", Path(folder, "binaries/linux64", f"{model.coSimulation.modelIdentifier}.so"),
            Path(folder, "resources").as_uri(), model.guid, 1, 0.1, len(start),
            *[x for name, value in start.items() for x in (refs[name], value)]]
    done = sandbox.run(argv) if hidden else subprocess.run(list(map(str, argv)), capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(done.stderr[-2000:])
    return float(done.stderr.split("first step")[1].split()[0])


def main():
    print(f"machine: {describe()}")
    if sandbox.unavailable():
        print(f"no sandbox: {sandbox.unavailable()}")
        return
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        host = tmp / "fmu_host"
        subprocess.run(["cc", "-O1", "-o", str(host), str(HERE.parent / "tests/c_host/fmu_host.c"), "-ldl",
                        "-lpthread"], check=True)
        print(f"{'FMU':18s} {'zipped MB':>10s} {'extracted MB':>13s} {'ordinary s':>11s} {'self-contained s':>17s}"
              f" {'ratio':>6s}")
        for name in COMPONENTS:
            builds = {kind: build_fmu(name, output=tmp / kind, fmi=2, self_contained=kind == "portable")
                      for kind in ("ordinary", "portable")}
            times = {kind: statistics.median(first_step(host, fmu, tmp / f"{kind}_{name}_{k}", kind == "portable")
                                             for k in range(3)) for kind, fmu in builds.items()}
            with zipfile.ZipFile(builds["portable"]) as archive:
                extracted = sum(info.file_size for info in archive.infolist())
            print(f"{name:18s} {builds['portable'].stat().st_size / 1e6:10.1f} {extracted / 1e6:13.1f} "
                  f"{times['ordinary']:11.2f} {times['portable']:17.2f} {times['portable'] / times['ordinary']:6.2f}",
                  flush=True)


if __name__ == "__main__":
    main()
