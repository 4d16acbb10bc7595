"""The package as a user gets it: the wheel installed into a fresh virtual environment outside
the checkout, its command run from an empty working directory, with the same results as the
checkout and nothing written into the installed package."""

import json
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from seacosim.orchestration.homing.results import run_homing_system
from seacosim.orchestration.shipped import SYSTEMS

CHECKOUT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(venv's seacosim command, its site-packages) with the wheel of this checkout installed.

    The wheel is built as pip builds it (isolated, from pyproject.toml). The venv sees this
    environment's third-party packages through a path entry (so that the test does not download
    them again) but not this checkout: pip still checks every dependency the wheel declares."""
    root = tmp_path_factory.mktemp("wheel")
    # from the files git would ship (tracked or not ignored), so that no build output of the
    # checkout (setuptools' build/lib, an in-place extension) can slip into the wheel
    listed = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"], cwd=CHECKOUT,
                            capture_output=True, check=True).stdout.decode().split("\0")
    source = root / "source"
    for name in filter(None, listed):
        if (CHECKOUT / name).is_file():
            (source / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(CHECKOUT / name, source / name)
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "-w", str(root / "dist"),
                    str(source)], check=True, capture_output=True)
    wheel = next((root / "dist").glob("seacosim-*.whl"))
    venv = root / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    python = venv / "bin" / "python"
    own = Path(subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                              capture_output=True, text=True, check=True).stdout.strip())
    (own / "third_party.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    subprocess.run([str(python), "-m", "pip", "install", "--quiet", "--no-index", str(wheel)], check=True,
                   capture_output=True)
    return venv / "bin" / "seacosim", own / "seacosim"


def _files(folder):
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if "__pycache__" not in p.parts)


@pytest.mark.slow
def test_installed_wheel_builds_runs_and_validates_from_any_folder(installed, tmp_path, fmu_dir):
    seacosim, package = installed
    assert (package / "orchestration" / "systems" / "medusa_fourier" / "SystemStructure.ssd").is_file()
    assert (package / "controllers" / "tortuga_steering" / "tortuga_lut.npz").is_file()
    before = _files(package)
    work = tmp_path / "work"
    work.mkdir()

    def run(*args):
        done = subprocess.run([str(seacosim), *args], cwd=work, capture_output=True, text=True)
        assert done.returncode == 0, done.stderr[-3000:]
        return done.stdout

    run("build")
    names = ["FourierHoming", "MedusaPlant", "MpcHoming", "SwitchingHoming", "ThrusterPower", "TortugaAllocation",
             "TortugaPlant", "TortugaSteering", "TortugaVelocity"]
    for folder in ("fmus", "fmus3"):  # both FMI versions by default
        assert sorted(p.stem for p in (work / "build" / folder).glob("*.fmu")) == names
    assert sorted(p.stem for p in (work / "build" / "systems").glob("*.ssp")) == sorted(SYSTEMS)
    checkout = run_homing_system("medusa_fourier", fmu_dir=fmu_dir)
    for system in ("medusa_fourier", "build/systems/medusa_fourier.ssp", "medusa_fourier_fmi3",
                   "build/systems/medusa_fourier_fmi3.ssp"):
        metrics = json.loads(run("run", system, "--json").splitlines()[-1])
        assert metrics["J_ISE"] == pytest.approx(checkout["J_ISE"], rel=1e-12), system
        assert metrics["J_E"] == pytest.approx(checkout["J_E"], rel=1e-12), system
    report = run("validate")
    assert report.count(": OK") == 2 * len(names) + len(SYSTEMS)
    run("lut", "--step-deg", "10", "--output", "lut.npz")
    assert (work / "lut.npz").is_file() and (work / "lut.gains.csv").is_file()
    assert _files(package) == before  # outputs went to the working directory, not the package
    assert not list(package.rglob("*.nbi"))  # nor numba's cache
