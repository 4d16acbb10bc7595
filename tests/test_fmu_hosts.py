"""The FMUs in hosts other than the project's master: a host that frees them and deletes their
folders over and over (FMI 2.0 and FMI 3.0), a C program with no Python of its own, every
resource URI form FMI 2.0 allows, a missing bundle, a wrong GUID, and Python environments that
lack numba, scipy or nlopt."""

import json
import math
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from seacosim.components import COMPONENTS
from seacosim.fmu_folders import fmi3_folder
from seacosim.orchestration.instance import Instance, RunError
from seacosim.orchestration.system import Component

HERE = Path(__file__).resolve().parent
RUNS = HERE / "fmu_host_runs.py"
NUMPY_ONLY = [name for name, c in COMPONENTS.items() if c.requires == ("numpy",)]
CC = shutil.which("cc") or shutil.which("gcc")


def host_run(python, *args, env=None):
    done = subprocess.run([str(python), str(RUNS), *map(str, args)], capture_output=True, text=True, env=env,
                          cwd=HERE.parent if env is None else None)
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.slow
def test_free_delete_and_instantiate_again_100_cycles_in_one_process(fmu_dir):
    result = host_run(sys.executable, "cycles", fmu_dir, 100, 20)
    print(f"\n{result['runs']} FMU runs in one process (100 measured rounds x {len(result['fmus'])} FMUs after "
          f"{result['warmup']} warm-up rounds): RSS growth {result['rss_growth_per_fmu_cycle']:.0f} B per "
          f"instantiate / step / free / delete cycle, {result['rss_growth_per_round']:.0f} B per round of nine")
    assert result["failures"] == []
    assert result["runs"] == 120 * len(COMPONENTS) and len(result["fmus"]) == len(COMPONENTS)
    assert result["same_outputs"]  # a fresh folder gives the same run
    # pythonfmu's export library leaked 13 KB per cycle. This round measures 1.5 - 1.6 KB per cycle
    # over the nine (59 B with the previous round's bundles): MpcHoming, whose prediction is now
    # read from numba's disk cache, grows about 2 KB per cycle of its own (0 before); the others
    # measure alike with either round's code, slave base class and C library (README)
    assert result["rss_growth_per_fmu_cycle"] < 4096


@pytest.mark.slow
def test_fmi3_fmus_free_delete_and_instantiate_again_in_one_process(fmu_dir):
    result = host_run(sys.executable, "cycles", fmi3_folder(fmu_dir), 60, 20)
    print(f"\n{result['runs']} FMI 3.0 FMU runs in one process: RSS growth {result['rss_growth_per_fmu_cycle']:.0f} B "
          "per cycle")
    assert result["failures"] == [] and result["same_outputs"]
    assert result["runs"] == 80 * len(COMPONENTS) and len(result["fmus"]) == len(COMPONENTS)
    assert result["rss_growth_per_fmu_cycle"] < 4096


def test_numpy_only_fmus_do_not_import_numba_where_it_is_installed(fmu_dir):
    result = host_run(sys.executable, "once", fmu_dir, *NUMPY_ONLY)
    assert set(result["runs"].values()) == {"ok"} and len(result["runs"]) == 7
    assert result["numba_imported"] is False


def test_instantiate_without_resources_or_with_a_wrong_guid_fails_cleanly(fmus, tmp_path):
    model = read_model_description(str(fmus["FourierHoming"]))
    for case in ("no resources", "wrong guid", "no slave module"):
        folder = extract(str(fmus["FourierHoming"]), str(tmp_path / case.replace(" ", "_")))
        guid = model.guid
        if case == "no resources":
            shutil.rmtree(Path(folder, "resources"))
        elif case == "wrong guid":
            guid = "{00000000-0000-0000-0000-000000000000}"
        else:
            next(Path(folder, "resources").glob("fourierhoming_*.py")).unlink()
        slave = FMU2Slave(guid=guid, unzipDirectory=folder, modelIdentifier="FourierHoming", instanceName=case)
        with pytest.raises(Exception, match="Failed to instantiate"):
            slave.instantiate()
        slave.freeLibrary()


def test_master_names_an_fmu_that_cannot_instantiate(fmus, tmp_path):
    broken = tmp_path / "NoResources.fmu"
    with zipfile.ZipFile(fmus["MedusaPlant"]) as source, zipfile.ZipFile(broken, "w") as target:
        for info in source.infolist():
            if not info.filename.startswith("resources/"):
                target.writestr(info, source.read(info))
    component = Component("Plant", broken, {}, read_model_description(str(broken)))
    with pytest.raises(RunError, match="FMU Plant .*loader.txt is missing"):
        Instance(component)


def _site_with(tmp_path, name, modules):
    """A venv whose only packages are the top-level ones `modules` import (symlinked from this
    environment), with no pip and none of this environment's other packages."""
    probe = ("import sys, json, sysconfig\n" + "".join(f"import {m}\n" for m in modules)
             + "site = sysconfig.get_paths()['purelib']\n"
             "print(json.dumps(sorted({m.split('.')[0] for m, mod in list(sys.modules.items())"
             " if (getattr(mod, '__file__', None) or '').startswith(site)})))")
    tops = json.loads(subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                                     check=True).stdout)
    site_packages = Path(subprocess.run([sys.executable, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                                        capture_output=True, text=True, check=True).stdout.strip())
    assert "seacosim" not in tops
    venv = tmp_path / name
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    linked = venv / "linked"
    linked.mkdir()
    for entry in site_packages.iterdir():
        base = entry.name.split(".")[0].split("-")[0]
        if base in tops and not base.startswith("_") and (entry.is_dir() or entry.suffix in (".py", ".so")):
            (linked / entry.name).symlink_to(entry)
    own = Path(subprocess.run([str(venv / "bin/python"), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                              capture_output=True, text=True, check=True).stdout.strip())
    (own / "linked.pth").write_text(str(linked) + "\n")
    return venv / "bin/python"


FMPY = ["numpy", "fmpy", "fmpy.fmi2", "fmpy.model_description", "lxml.etree"]  # fmpy imports lxml when it reads


def test_fmus_in_a_python_with_only_fmpy_and_numpy(fmu_dir, tmp_path):
    python = _site_with(tmp_path, "fmpy_numpy", FMPY)
    result = host_run(python, "once", fmu_dir)["runs"]
    assert {name for name, outcome in result.items() if outcome == "ok"} == set(NUMPY_ONLY)
    assert "TortugaSteering needs the Python packages numpy, nlopt" in result["TortugaSteering"]
    assert "missing: nlopt" in result["TortugaSteering"]
    assert "missing: scipy" in result["MpcHoming"]


def test_mpc_and_steering_run_without_numba(fmu_dir, tmp_path):
    python = _site_with(tmp_path, "no_numba", FMPY + ["scipy.optimize", "nlopt"])
    result = host_run(python, "once", fmu_dir, "MpcHoming", "TortugaSteering")
    assert result["runs"] == {"MpcHoming": "ok", "TortugaSteering": "ok"}
    assert result["numba_imported"] is False


# ---- a C host ----

def _compiled(tmp_path_factory, name):
    """tests/c_host/<name>.c compiled; the test is skipped where no C compiler exists."""
    if CC is None:
        pytest.skip("no C compiler (cc or gcc): the C host tests are skipped")
    exe = tmp_path_factory.mktemp("c_host") / name
    subprocess.run([CC, "-O1", "-Wall", "-o", str(exe), str(HERE / "c_host" / f"{name}.c"), "-ldl"], check=True)
    return exe


@pytest.fixture(scope="module")
def c_host(tmp_path_factory):
    return _compiled(tmp_path_factory, "fmu_host")


def _c_env():
    """A host's environment with nothing pointing at a Python: no LD_PRELOAD, PYTHONPATH, PYTHONHOME."""
    return {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}


def _unpacked(fmu, folder):
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(folder)
    model = read_model_description(str(fmu))
    return Path(folder), model, Path(folder) / "binaries/linux64" / f"{model.coSimulation.modelIdentifier}.so"


def _vrs(model, names):
    by_name = {v.name: v.valueReference for v in model.modelVariables}
    return [str(by_name[name]) for name in names]


def test_c_host_runs_plant_and_homing_law_as_fmpy_does(c_host, fmus, tmp_path):
    names = ["x", "y", "psi", "a_port", "a_starboard"]
    plant_dir, plant, plant_lib = _unpacked(fmus["MedusaPlant"], tmp_path / "plant")
    law_dir, law, law_lib = _unpacked(fmus["FourierHoming"], tmp_path / "law")
    steps, h = 3000, 0.1
    done = subprocess.run(
        [str(c_host), "loop", str(plant_lib), (plant_dir / "resources").as_uri(), plant.guid,
         str(law_lib), (law_dir / "resources").as_uri(), law.guid, str(steps), str(h),
         *_vrs(plant, names), *_vrs(law, names)], capture_output=True, text=True, env=_c_env())
    assert done.returncode == 0, done.stderr[-2000:]
    theirs = [[float(v) for v in line.split()] for line in done.stdout.splitlines()]
    # the same loop through fmpy in this process
    slaves = {}
    for key, fmu, model in (("plant", fmus["MedusaPlant"], plant), ("law", fmus["FourierHoming"], law)):
        slaves[key] = FMU2Slave(guid=model.guid, unzipDirectory=extract(str(fmu)),
                                modelIdentifier=model.coSimulation.modelIdentifier, instanceName=key)
        slaves[key].instantiate()
        slaves[key].setupExperiment(startTime=0.0)
        slaves[key].enterInitializationMode()
        slaves[key].exitInitializationMode()
    pv, lv = [list(map(int, _vrs(m, names))) for m in (plant, law)]
    ours = []
    for i in range(steps + 1):
        pose = slaves["plant"].getReal(pv[:3])
        slaves["law"].setReal(lv[:3], pose)
        commands = slaves["law"].getReal(lv[3:])
        slaves["plant"].setReal(pv[3:], commands)
        ours.append([i * h, *pose, *commands])
        if i < steps:
            slaves["plant"].doStep(i * h, h)
            slaves["law"].doStep(i * h, h)
    for slave in slaves.values():
        slave.terminate()
        slave.freeInstance()
        shutil.rmtree(slave.unzipDirectory, ignore_errors=True)
    assert len(theirs) == len(ours) == steps + 1
    worst = max(abs(a - b) / max(1.0, abs(b)) for row_a, row_b in zip(theirs, ours) for a, b in zip(row_a, row_b))
    assert worst <= 1e-12
    assert math.hypot(*theirs[-1][1:3]) < math.hypot(*theirs[0][1:3])  # it does go home


@pytest.mark.parametrize("form", ["file:///", "file:/", "file://localhost/", "percent-encoded"])
def test_c_host_instantiates_with_every_resource_uri_form(c_host, fmus, tmp_path, form):
    folder = tmp_path / ("a folder with spaces, ü and 100%" if form == "percent-encoded" else "plain")
    unpacked, model, lib = _unpacked(fmus["MedusaPlant"], folder)
    resources = str(unpacked / "resources")
    uri = {"file:///": "file://" + resources, "file:/": "file:" + resources,
           "file://localhost/": "file://localhost" + resources,
           "percent-encoded": (unpacked / "resources").as_uri()}[form]
    if form == "percent-encoded":
        assert "%20" in uri and "%25" in uri and "%C3%BC" in uri
    done = subprocess.run([str(c_host), "instantiate", str(lib), uri, model.guid], capture_output=True, text=True,
                          env=_c_env())
    assert (done.returncode, done.stdout.strip()) == (0, "instance"), done.stderr[-2000:]


def test_c_host_gets_null_not_a_crash_for_a_folder_without_resources(c_host, fmus, tmp_path):
    unpacked, model, lib = _unpacked(fmus["FourierHoming"], tmp_path / "fmu")
    shutil.rmtree(unpacked / "resources")
    done = subprocess.run([str(c_host), "instantiate", str(lib), (unpacked / "resources").as_uri(), model.guid],
                          capture_output=True, text=True, env=_c_env())
    assert (done.returncode, done.stdout.strip()) == (0, "NULL")
    assert "resources folder" in done.stderr and "is not there" in done.stderr
    wrong = subprocess.run([str(c_host), "instantiate", str(lib), "file:///nowhere/resources", "not-the-guid"],
                           capture_output=True, text=True, env=_c_env())
    assert (wrong.returncode, wrong.stdout.strip()) == (0, "NULL")


# ---- an FMI 3.0 C host ----

@pytest.fixture(scope="module")
def c_host3(tmp_path_factory):
    return _compiled(tmp_path_factory, "fmu3_host")


def _unpacked3(fmu, folder):
    """(resource path as FMI 3.0 passes it, model, library) of an FMI 3.0 FMU extracted to `folder`."""
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(folder)
    model = read_model_description(str(fmu))
    return f"{Path(folder) / 'resources'}/", model, Path(folder) / "binaries/x86_64-linux" / \
        f"{model.coSimulation.modelIdentifier}.so"


def test_fmi3_c_host_runs_plant_and_homing_law_as_the_fmi2_c_host_does(c_host, c_host3, fmus, fmus3, tmp_path):
    names = ["x", "y", "psi", "a_port", "a_starboard"]
    steps, h = 3000, 0.1
    rows = []
    for host, build in ((c_host, fmus), (c_host3, fmus3)):
        libs, vrs = [], []
        for name in ("MedusaPlant", "FourierHoming"):
            folder = tmp_path / host.name / name
            if build is fmus:  # FMI 2.0 takes a URI of the folder
                unpacked, model, lib = _unpacked(build[name], folder)
                resources = (unpacked / "resources").as_uri()
            else:
                resources, model, lib = _unpacked3(build[name], folder)
            libs += [str(lib), resources, model.guid]
            vrs += _vrs(model, names)
        done = subprocess.run([str(host), "loop", *libs, str(steps), str(h), *vrs], capture_output=True, text=True,
                              env=_c_env())
        assert done.returncode == 0, done.stderr[-2000:]
        rows.append(np.array([[float(v) for v in line.split()] for line in done.stdout.splitlines()]))
    assert rows[1].shape == (steps + 1, 6)
    assert np.all(np.abs(rows[1] - rows[0]) <= 1e-12 * np.maximum(1.0, np.abs(rows[0])))


@pytest.mark.parametrize("form", ["native", "no trailing separator", "file URI"])
def test_fmi3_c_host_instantiates_from_an_awkward_folder(c_host3, fmus3, tmp_path, form):
    resources, model, lib = _unpacked3(fmus3["MedusaPlant"], tmp_path / "a folder with spaces, ü and 100%")
    path = {"native": resources, "no trailing separator": resources.rstrip("/"),
            "file URI": Path(resources).as_uri()}[form]
    done = subprocess.run([str(c_host3), "instantiate", str(lib), path, model.guid], capture_output=True, text=True,
                          env=_c_env())
    assert (done.returncode, done.stdout.strip()) == (0, "instance"), done.stderr[-2000:]


def test_fmi3_c_host_gets_null_for_a_wrong_token_and_a_discard_for_nan(c_host3, fmus3, tmp_path):
    resources, model, lib = _unpacked3(fmus3["MedusaPlant"], tmp_path / "fmu")
    wrong = subprocess.run([str(c_host3), "instantiate", str(lib), resources, "not-the-token"], capture_output=True,
                           text=True, env=_c_env())
    assert (wrong.returncode, wrong.stdout.strip()) == (0, "NULL")
    assert "instantiation token not-the-token does not match" in wrong.stderr
    done = subprocess.run([str(c_host3), "nan", str(lib), resources, model.guid, _vrs(model, ["a_port"])[0]],
                          capture_output=True, text=True, env=_c_env())
    assert done.returncode == 0, done.stderr[-2000:]
    # the NaN is not taken (OK, an error logged naming it); the step is discarded, terminateSimulation set
    assert done.stdout.split() == ["0", "2", "1", "0"]
    assert "a_port = nan is not a finite number" in done.stderr


def _libpythons():
    """(version folder, libpython, its python) for every shared libpython this machine offers."""
    found = []
    for library in sorted(Path.home().glob(".pyenv/versions/*/lib/libpython*.so.1.0")) + \
            sorted(Path("/usr/lib/x86_64-linux-gnu").glob("libpython*.so.1.0")):
        version = library.name.removeprefix("libpython").split(".so")[0].rstrip("m")
        home = library.parent.parent
        python = home / "bin" / f"python{version}" if ".pyenv" in str(library) else Path(f"/usr/bin/python{version}")
        found.append((f"{home.name if '.pyenv' in str(library) else 'system'} {version}", library, python))
    return found


def test_an_fmu_against_every_libpython_of_the_machine(c_host, fmus, tmp_path):
    """An ordinary build in a C host pointed at each libpython (SEACOSIM_LIBPYTHON, SEACOSIM_PYTHON):
    the build's environment runs it; every other Python gives NULL with the reason, never a crash."""
    found = _libpythons()
    if not found:
        pytest.skip("no shared libpython on this machine besides the build's")
    unpacked, model, lib = _unpacked(fmus["MedusaPlant"], tmp_path / "fmu")
    outcomes = {}
    for label, library, python in found + [("the build's environment", Path(_libpython_of_this()), Path(sys.executable))]:
        done = subprocess.run([str(c_host), "instantiate", str(lib), (unpacked / "resources").as_uri(), model.guid],
                              capture_output=True, text=True,
                              env=dict(_c_env(), SEACOSIM_LIBPYTHON=str(library), SEACOSIM_PYTHON=str(python)))
        assert done.returncode == 0 and done.stdout.strip() in ("instance", "NULL"), (label, done.stderr[-1500:])
        reason = done.stderr.strip().splitlines()[-1] if done.stdout.strip() == "NULL" else "runs"
        assert reason, label
        outcomes[label] = reason
    print("\n" + "\n".join(f"{label}: {reason}" for label, reason in outcomes.items()))
    assert outcomes["the build's environment"] == "runs"
    # a Python with numpy runs it (pyenv's 3.11 has its own); the others say why not
    assert all(reason == "runs" or "missing: numpy" in reason or "lacks part of the Python C API" in reason
               for reason in outcomes.values()), outcomes


def _libpython_of_this():
    import sysconfig

    return str(Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("INSTSONAME"))
