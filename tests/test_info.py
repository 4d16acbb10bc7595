"""`seacosim info` and `--version`: what a user finds out without the repository. info lists
every variable as the FMU's own modelDescription declares it (read here with ElementTree,
independently of fmpy), and a system's values for its parameters."""

import json
import zipfile
from importlib import metadata
from xml.etree import ElementTree as ET

import pytest

from seacosim.cli import main


def declared(fmu):
    """{name: (causality, unit, min, max, start)} of an FMI 2.0 modelDescription (a unit given by
    the variable's declaredType where the variable gives none)."""
    with zipfile.ZipFile(fmu) as archive:
        root = ET.fromstring(archive.read("modelDescription.xml"))
    types = {t.get("name"): next(iter(t)) for t in root.iter("SimpleType")}
    result = {}
    for v in root.iter("ScalarVariable"):
        typed = next(iter(v))
        declared_type = types.get(typed.get("declaredType"))
        unit = typed.get("unit") or (declared_type.get("unit") if declared_type is not None else None)
        result[v.get("name")] = (v.get("causality"), unit or "",
                                 *(as_value(typed.get(k)) for k in ("min", "max", "start")))
    return result


def printed_json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def as_value(value):
    """A number as a float (the XML writes 0 and 0.0 alike), a String's text as it is."""
    try:
        return None if value is None else float(value)
    except ValueError:
        return value


@pytest.mark.parametrize("name", ["MedusaPlant", "ThrusterPower", "FourierHoming"])
def test_info_of_an_fmu_lists_every_variable_as_its_model_description_declares_it(name, fmu_dir, capsys):
    fmu = fmu_dir / f"{name}.fmu"
    described = printed_json(capsys, ["info", str(fmu), "--json"])
    listed = {v["name"]: (v["causality"], v["unit"], as_value(v["min"]), as_value(v["max"]), as_value(v["start"]))
              for v in described["variables"]}
    assert listed == declared(fmu)
    assert described["model"] == name and described["fmi_version"] == "2.0"
    assert described["default_experiment"] == {"start_time": 0.0, "stop_time": 1600.0, "step_size": 0.1}
    assert "linux64" in described["platforms"]
    printed = main(["info", str(fmu)]) == 0 and capsys.readouterr().out
    for v in described["variables"]:  # the text form names each, with its unit
        words = next(line.split() for line in printed.splitlines() if line.split()[1:2] == [v["name"]])
        assert words[0] == v["causality"] and words[2] == (v["unit"] or "-")


def test_info_of_a_system_gives_each_parameter_the_value_of_the_system(fmu_dir, capsys):
    described = printed_json(capsys, ["info", "medusa_fourier", "--fmus", str(fmu_dir), "--json"])
    components = {c["name"]: c for c in described["components"]}
    assert set(components) == {"Plant", "Controller", "Power"}
    lam = next(v for v in components["Controller"]["variables"] if v["name"] == "lambda")
    assert lam["system_value"] == 0.05 and lam["unit"] == "1" and (lam["min"], lam["max"]) == (0.0, 1.0)
    x0 = next(v for v in components["Plant"]["variables"] if v["name"] == "x0")
    assert x0["system_value"] == 70.26 and x0["unit"] == "m"
    for name, component in components.items():  # each component's variables are its FMU's
        assert {v["name"] for v in component["variables"]} == set(declared(fmu_dir / component["fmu"].rsplit("/", 1)[1]))
    assert "Plant.x -> Controller.x" in described["connections"]
    assert (described["start_time"], described["stop_time"], described["step_size"]) == (0.0, 1600.0, 0.1)


def test_version_is_the_installed_distributions(capsys):
    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0
    assert capsys.readouterr().out.strip() == f"seacosim {metadata.version('seacosim')}"


@pytest.mark.parametrize(("name", "hint"), [("medusa_fourer", " (did you mean medusa_fourier?)"), ("nosuch", "")])
def test_an_unknown_system_name_lists_the_shipped_systems(name, hint, fmu_dir, capsys):
    assert main(["run", name, "--fmus", str(fmu_dir)]) == 2
    error = capsys.readouterr().err
    assert f"system file not found: {name}{hint}; the shipped systems are medusa_fourier, " in error
    assert main(["info", name]) == 2
    assert "tortuga_steered" in capsys.readouterr().err
