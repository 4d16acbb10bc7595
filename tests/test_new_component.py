"""Adding a component is adding a folder: a controller written into a temporary copy of the
tree, with no other file changed, is found by the registry and setup.py's package list, built,
validated (`seacosim validate`, fmpy's checks) and run against the MEDUSA plant in a system."""

import csv
import json
import os
import runpy
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import setuptools

import seacosim

REPO = Path(__file__).resolve().parents[1]
TOP = ("seacosim", "fmus", "controllers", "orchestration")  # as pyproject's package-dir installs them
NEW = {
    "__init__.py": '''"""HoldHoming: the working thruster held at a constant command (a test's component)."""

from seacosim.components import FmuComponent

COMPONENT = FmuComponent("HoldHoming", __name__)
''',
    "model.py": '''"""The hold law: the working stern thruster at a0, saturated (eq. 17)."""

from seacosim.conventions import FAILED_STARBOARD, saturate


def hold_law(a0, a_min, a_max, failed_thruster):
    a = saturate(a0, a_min, a_max)
    return (a, 0.0) if failed_thruster == FAILED_STARBOARD else (0.0, a)
''',
    "fmu.py": '''"""HoldHoming FMU."""

from seacosim.connectors import MEDUSA_HOMING
from seacosim.controllers.hold_homing.model import hold_law
from seacosim.controllers.homing_ports import homing_ports
from seacosim.fmi_slave import CheckedSlave, PARAMETER, Port


class HoldHoming(CheckedSlave):
    description = "The working thruster held at a constant command"
    terminals = (MEDUSA_HOMING,)
    ports = homing_ports() + (Port("a0", PARAMETER, "%", "the command held", 35.0, min=-100.0, max=100.0),)

    def output(self, name):
        a_port, a_starboard = hold_law(self.a0, self.a_min, self.a_max, self.failed_thruster)
        return a_port if name == "a_port" else a_starboard
''',
    "README.md": "# HoldHoming\n\nA test's component.\n",
}


@pytest.fixture(scope="module")
def tree(tmp_path_factory):
    """(the checkout copied with the new folder, the same laid out as installed)."""
    root = tmp_path_factory.mktemp("new_component")
    checkout = root / "checkout"
    for name in (*TOP, "setup.py", "pyproject.toml"):
        source = REPO / name
        if source.is_dir():
            shutil.copytree(source, checkout / name, ignore=shutil.ignore_patterns("__pycache__", "*.so"))
        else:
            shutil.copy(source, checkout / name)
    folder = checkout / "controllers" / "hold_homing"
    folder.mkdir()
    for name, text in NEW.items():
        (folder / name).write_text(text)
    installed = root / "site" / "seacosim"
    shutil.copytree(checkout / "seacosim", installed)
    for name in TOP[1:]:
        shutil.copytree(checkout / name, installed / name)
    for library in Path(seacosim.__file__).parent.glob("_fmi*_python*.so"):  # the package's built FMI binaries
        shutil.copy(library, installed / library.name)
    return checkout, installed.parent


def seacosim_cli(site, *args, cwd):
    env = {**os.environ, "PYTHONPATH": str(site)}
    result = subprocess.run([sys.executable, "-m", "seacosim.cli", *map(str, args)], cwd=cwd, env=env,
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stdout + result.stderr
    return result.stdout


def test_setup_finds_the_new_folder(tree, monkeypatch):
    checkout, _ = tree
    found = {}
    monkeypatch.setattr(setuptools, "setup", lambda **kwargs: found.update(kwargs))
    monkeypatch.chdir(checkout)
    runpy.run_path(str(checkout / "setup.py"))
    assert "seacosim.controllers.hold_homing" in found["packages"]
    assert "seacosim.controllers.fourier_homing" in found["packages"] and "seacosim" in found["packages"]


def test_the_new_controller_is_built_validated_and_run(tree, tmp_path):
    checkout, site = tree
    listed = subprocess.run([sys.executable, "-c", "from seacosim.components import COMPONENTS; print(list(COMPONENTS))"],
                            env={**os.environ, "PYTHONPATH": str(site)}, cwd=tmp_path, capture_output=True, text=True,
                            check=True)
    assert "HoldHoming" in listed.stdout and "FourierHoming" in listed.stdout
    fmus = tmp_path / "fmus"
    seacosim_cli(site, "build", "--fmi", "2", "--output", fmus, "HoldHoming", "MedusaPlant", "ThrusterPower",
                 cwd=tmp_path)
    # a system naming the new FMU, beside the shipped one it is written from
    system = tmp_path / "medusa_hold"
    system.mkdir()
    shipped = checkout / "orchestration" / "systems" / "medusa_switching"
    ssd = (shipped / "SystemStructure.ssd").read_text()
    ssd = ssd.replace("SwitchingHoming.fmu", "HoldHoming.fmu").replace('source="switching.ssv"', 'source="hold.ssv"')
    (system / "SystemStructure.ssd").write_text(ssd)
    shutil.copy(shipped / "chi0w.ssv", system)
    hold = (shipped / "switching.ssv").read_text()
    (system / "hold.ssv").write_text(hold[:hold.index("<ssv:Parameters>") + len("<ssv:Parameters>")] + '''
    <ssv:Parameter name="a0"><ssv:Real value="42.5"/></ssv:Parameter>
  </ssv:Parameters>
</ssv:ParameterSet>
''')
    seacosim_cli(site, "validate", system, "--fmus", fmus, cwd=tmp_path)
    output = tmp_path / "hold.csv"
    metrics = json.loads(seacosim_cli(site, "run", system, "--fmus", fmus, "--stop-time", "20", "--output", output,
                                      "--json", cwd=tmp_path))
    with open(output, newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 201 and metrics
    assert {float(row["Controller.a_port"]) for row in rows} == {42.5}  # the failed starboard: the port thruster works
    assert {float(row["Controller.a_starboard"]) for row in rows} == {0.0}
    assert float(rows[-1]["Plant.u"]) > 0.3  # one thruster at 42.5 %: 0.45 m/s after 20 s
