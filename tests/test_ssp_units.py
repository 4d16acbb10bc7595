"""SSP's units (orchestration/units.py): a parameter value given in another unit of its
variable's dimension is converted, one of another dimension or in a unit nobody defines is
refused naming it; a connector's unit must agree with its FMU variable's; and what else a system
file could get silently wrong: a value of another type, a parameter or a connector named twice."""

import math

import pytest

from seacosim.orchestration import units
from seacosim.orchestration.system import SystemFileError, load_system

from test_cosim import system_copy

KM = '<ssc:Unit name="km"><ssc:BaseUnit m="1" factor="1000"/></ssc:Unit>'
FURLONG = '<ssc:Unit name="furlong"><ssc:BaseUnit m="1" factor="201.168"/></ssc:Unit>'
SECOND = '<ssc:Unit name="s"><ssc:BaseUnit s="1"/></ssc:Unit>'
DEG = '<ssc:Unit name="deg"><ssc:BaseUnit rad="1" factor="0.017453292519943295"/></ssc:Unit>'
SSC = 'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"'


def with_x0(tmp_path, fmu_dir, value, unit, definitions=""):
    """medusa_fourier whose chi0w.ssv gives x0 = value in `unit`, with ssv:Units `definitions`."""
    folder = system_copy(tmp_path, "medusa_fourier", fmu_dir)
    ssv = folder / "chi0w.ssv"
    text = ssv.read_text().replace('<ssv:Real value="70.26"/></ssv:Parameter>\n    <ssv:Parameter name="y0">',
                                   f'<ssv:Real value="{value}" unit="{unit}"/></ssv:Parameter>\n    '
                                   '<ssv:Parameter name="y0">', 1)
    if definitions:
        text = text.replace("</ssv:Parameters>", f"</ssv:Parameters><ssv:Units {SSC}>{definitions}</ssv:Units>")
    ssv.write_text(text)
    return folder


@pytest.mark.parametrize("value, unit, definitions, x0", [
    ("0.07026", "km", KM, 70.26),
    ("0.349264", "furlong", FURLONG, 0.349264 * 201.168),
    ("70.26", "m", "", 70.26),  # the FMU's own unit: nothing to convert, nothing to define
])
def test_a_parameter_in_another_unit_of_its_dimension_is_converted(tmp_path, fmu_dir, value, unit, definitions, x0):
    system = load_system(with_x0(tmp_path, fmu_dir, value, unit, definitions))
    assert system.components["Plant"].parameters["x0"] == pytest.approx(x0, rel=1e-15)


@pytest.mark.parametrize("unit, definitions, message", [
    ("furlong", "", "parameter x0 (chi0w.ssv): unit 'furlong' is not defined"),
    ("km", "", "unit 'km' is not defined"),
    ("s", SECOND, "parameter x0 (chi0w.ssv): s (s) and m (m) are not of one dimension"),
])
def test_a_parameter_in_an_unknown_unit_or_another_dimension_is_refused(tmp_path, fmu_dir, unit, definitions, message):
    with pytest.raises(SystemFileError, match=message.replace("(", r"\(").replace(")", r"\)")):
        load_system(with_x0(tmp_path, fmu_dir, "1", unit, definitions))


def with_psi_connector(tmp_path, fmu_dir, unit, definitions=""):
    """medusa_fourier whose Controller's psi connector is declared in `unit`."""
    def edit(text):
        text = text.replace('<ssd:Connector name="psi" kind="input"><ssc:Real/>',
                            f'<ssd:Connector name="psi" kind="input"><ssc:Real unit="{unit}"/>')
        return text.replace("</ssd:System>", f"</ssd:System><ssd:Units>{definitions}</ssd:Units>") \
            if definitions else text
    return system_copy(tmp_path, "medusa_fourier", fmu_dir, edit)


def test_a_connector_unit_that_names_the_fmus_own_is_taken(tmp_path, fmu_dir):
    """The FMU declares psi in rad; the connector says rad too (defined in the SSD)."""
    rad = '<ssc:Unit name="rad"><ssc:BaseUnit rad="1"/></ssc:Unit>'
    system = load_system(with_psi_connector(tmp_path, fmu_dir, "rad", rad))
    connection = next(c for c in system.connections if (c.target, c.input) == ("Controller", "psi"))
    assert connection.convert == units.IDENTITY


def test_a_linear_transformation_of_a_connection_is_applied(tmp_path, fmu_dir):
    """ssc:LinearTransformation: target = factor * source + offset (as libcosim applies it): the
    controller sees x shifted by 10 m, as a system whose recovery point is 10 m along -x would."""
    from seacosim.orchestration.cosim import run_system

    folder = system_copy(tmp_path, "medusa_fourier", fmu_dir, lambda t: t.replace(
        '<ssd:Connection startElement="Plant" startConnector="x" endElement="Controller" endConnector="x"/>',
        '<ssd:Connection startElement="Plant" startConnector="x" endElement="Controller" endConnector="x">'
        '<ssc:LinearTransformation factor="1" offset="10"/></ssd:Connection>'))
    shifted = run_system(folder, stop_time=20.0)
    moved = run_system("medusa_fourier", stop_time=20.0, fmu_dir=fmu_dir, sets=["Controller.x_r=-10"])
    column = shifted.columns.index("Controller.a_port")
    assert [row[column] for row in shifted.rows] == pytest.approx([row[column] for row in moved.rows], rel=1e-12)


@pytest.mark.parametrize("unit, definitions, message", [
    ("deg", "", "SSD connector 'psi' (unit 'deg'): unit 'deg' is not defined"),
    ("s", SECOND, "SSD connector 'psi' is declared in s, the FMU's variable is in rad"),
    ("deg", DEG, "SSD connector 'psi' is declared in deg, the FMU's variable is in rad"),
])
def test_a_connector_in_an_unknown_unit_or_another_dimension_is_refused(tmp_path, fmu_dir, unit, definitions, message):
    with pytest.raises(SystemFileError, match=message.replace("(", r"\(").replace(")", r"\)")):
        load_system(with_psi_connector(tmp_path, fmu_dir, unit, definitions))


def test_conversions_follow_factor_and_offset():
    kelvin = units.Unit("K", (0, 0, 0, 0, 1, 0, 0, 0))
    celsius = units.Unit("degC", kelvin.exponents, 1.0, 273.15)
    fahrenheit = units.Unit("degF", kelvin.exponents, 5 / 9, 273.15 - 32 * 5 / 9)
    assert units.conversion(celsius, kelvin, "t", ValueError)(20.0) == pytest.approx(293.15)
    assert units.conversion(celsius, fahrenheit, "t", ValueError)(100.0) == pytest.approx(212.0)
    assert units.conversion(fahrenheit, celsius, "t", ValueError)(-40.0) == pytest.approx(-40.0)
    metre = units.Unit("m", (0, 1, 0, 0, 0, 0, 0, 0))
    with pytest.raises(ValueError, match="t: K .* and m .* are not of one dimension"):
        units.conversion(kelvin, metre, "t", ValueError)
    assert units.conversion(None, metre, "t", ValueError) == units.IDENTITY


@pytest.mark.parametrize("edit, message", [
    (lambda ssd, ssv: (ssd, ssv.replace('<ssv:Real value="0.05"/>', '<ssv:String value="0.95"/>')),
     "parameter lambda (fourier.ssv) is given as ssv:String; the FMU's variable is Real"),
    (lambda ssd, ssv: (ssd, ssv.replace("</ssv:Parameters>", '<ssv:Parameter name="lambda"><ssv:Real value="0.5"/>'
                                                             "</ssv:Parameter></ssv:Parameters>")),
     "component Controller: parameter lambda is given twice in fourier.ssv"),
    (lambda ssd, ssv: (ssd.replace('<ssd:Connector name="y" kind="input"><ssc:Real/></ssd:Connector>',
                                   '<ssd:Connector name="y" kind="input"><ssc:Real/></ssd:Connector>'
                                   '<ssd:Connector name="y" kind="input"><ssc:Real/></ssd:Connector>'), ssv),
     "component Controller: two SSD connectors are named 'y'"),
])
def test_what_a_system_file_could_get_silently_wrong_is_refused(tmp_path, fmu_dir, edit, message):
    folder = system_copy(tmp_path, "medusa_fourier", fmu_dir)
    ssd, ssv = folder / "SystemStructure.ssd", folder / "fourier.ssv"
    new_ssd, new_ssv = edit(ssd.read_text(), ssv.read_text())
    ssd.write_text(new_ssd)
    ssv.write_text(new_ssv)
    with pytest.raises(SystemFileError, match=message.replace("(", r"\(").replace(")", r"\)")):
        load_system(folder)


def test_a_later_binding_overrides_an_earlier_one_with_a_warning(tmp_path, fmu_dir):
    """SSP applies bindings in order: a second .ssv for the Controller sets lambda again."""
    folder = system_copy(tmp_path, "medusa_fourier", fmu_dir, lambda t: t.replace(
        '<ssd:ParameterBinding source="fourier.ssv"/>',
        '<ssd:ParameterBinding source="fourier.ssv"/><ssd:ParameterBinding source="again.ssv"/>'))
    (folder / "again.ssv").write_text((folder / "fourier.ssv").read_text().replace(
        '<ssv:Real value="0.05"/>', '<ssv:Real value="0.5"/>').replace(
        '<ssv:Parameter name="failed_thruster"><ssv:Integer value="1"/></ssv:Parameter>', ""))
    system = load_system(folder)
    assert system.components["Controller"].parameters["lambda"] == 0.5
    assert "component Controller: parameter lambda of fourier.ssv is overridden by again.ssv" in system.warnings
    assert math.isclose(system.components["Controller"].parameters["failed_thruster"], 1)


def test_a_binding_prefix_selects_the_prefixed_parameters(tmp_path, fmu_dir):
    """SSP: a ParameterBinding's prefix names the parameters of its source that are this
    component's (the prefix taken off); the others are not applied, with a warning."""
    folder = system_copy(tmp_path, "medusa_fourier", fmu_dir, lambda t: t.replace(
        '<ssd:ParameterBinding source="fourier.ssv"/>', '<ssd:ParameterBinding source="fourier.ssv" prefix="Law."/>'))
    ssv = folder / "fourier.ssv"
    ssv.write_text(ssv.read_text().replace('name="lambda"', 'name="Law.lambda"'))
    system = load_system(folder)
    assert system.components["Controller"].parameters == {"lambda": 0.05}
    assert ("component Controller: parameter failed_thruster of fourier.ssv does not begin with the binding's "
            "prefix 'Law.'; not applied") in system.warnings


def test_a_system_description_larger_than_one_is_refused_unread(tmp_path, fmu_dir):
    from seacosim.orchestration.system import MAX_DESCRIPTION_BYTES

    folder = system_copy(tmp_path, "medusa_fourier", fmu_dir)
    with open(folder / "chi0w.ssv", "ab") as f:
        f.truncate(MAX_DESCRIPTION_BYTES + 1)
    with pytest.raises(SystemFileError, match="chi0w.ssv: 67108865 bytes, more than the 64 MiB"):
        load_system(folder)
