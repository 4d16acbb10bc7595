"""Packed .ssp archives, as `seacosim build` writes them and other tools take them: every shipped
system runs and validates from its archive, the archive's private extraction folder is gone
after the run however it ended, and a crafted archive is refused before anything runs."""

import tempfile
import zipfile
from pathlib import Path

import pytest

from seacosim.cli import main
from seacosim.fmu_build import pack_system
from seacosim.orchestration.homing.results import run_homing_system
from seacosim.orchestration.instance import RunError
from seacosim.orchestration.shipped import SYSTEMS
from seacosim.orchestration.system import SystemFileError, load_system


@pytest.fixture(scope="module")
def archives(fmu_dir, tmp_path_factory):
    folder = tmp_path_factory.mktemp("systems")
    return {name: pack_system(path, fmu_dir=fmu_dir, output=folder / f"{name}.ssp") for name, path in SYSTEMS.items()}


def _extraction_folders():
    return set(Path(tempfile.gettempdir()).glob("seacosim_ssp_*"))


@pytest.mark.parametrize("name", sorted(SYSTEMS))
def test_every_shipped_archive_validates_and_runs(name, archives, fmu_dir, capsys):
    assert main(["validate", str(archives[name])]) == 0
    assert f"{archives[name]}: OK" in capsys.readouterr().out
    before = _extraction_folders()
    packed = run_homing_system(archives[name], stop_time=2.0)
    folder = run_homing_system(name, stop_time=2.0, fmu_dir=fmu_dir)
    assert packed == folder  # the archive is the folder's system, FMUs inside
    assert _extraction_folders() == before


def test_archive_folder_is_removed_after_a_failing_run(archives):
    before = _extraction_folders()
    with pytest.raises(RunError, match="non-finite| is (inf|nan)"):
        run_homing_system(archives["medusa_fourier"], sets=["Plant.K=1"])
    assert _extraction_folders() == before


def test_cli_runs_an_archive_and_reports_a_missing_one(archives, capsys):
    assert main(["run", str(archives["medusa_switching"]), "--stop-time", "10", "--json"]) == 0
    assert '"J_ISE"' in capsys.readouterr().out
    assert main(["run", str(Path(archives["medusa_switching"]).with_name("nothing.ssp"))]) == 2
    assert "system file not found" in capsys.readouterr().err


@pytest.mark.parametrize("member", ["../escaped.txt", "/etc/escaped", "resources/../../escaped"])
def test_archive_member_outside_its_folder_is_refused(tmp_path, archives, member):
    crafted = tmp_path / "crafted.ssp"
    with zipfile.ZipFile(archives["medusa_fourier"]) as source, zipfile.ZipFile(crafted, "w") as target:
        for info in source.infolist():
            target.writestr(info, source.read(info))
        target.writestr(member, b"x")
    before = _extraction_folders()
    with pytest.raises(SystemFileError, match="would be extracted outside"):
        load_system(crafted)
    assert _extraction_folders() == before and not (tmp_path / "escaped.txt").exists()


def test_archive_that_is_not_a_zip_is_refused(tmp_path):
    bogus = tmp_path / "bogus.ssp"
    bogus.write_text("not a zip")
    with pytest.raises(SystemFileError, match="not an SSP archive"):
        load_system(bogus)
