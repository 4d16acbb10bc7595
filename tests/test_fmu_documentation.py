"""Each FMU's documentation/index.html, what a third-party tool shows its user: every variable
of the modelDescription in its table with the declared unit, start and range, the default
experiment, and the host requirements of that very build."""

import zipfile
from html.parser import HTMLParser
from xml.etree import ElementTree as ET

import pytest

from seacosim.components import COMPONENTS
from test_info import as_value, declared


class _Tables(HTMLParser):
    """Every table, as a list of rows, each a list of its cells' text."""

    def __init__(self, text):
        super().__init__()
        self.tables, self.cell = [], None
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        if tag == "table":
            self.tables.append([])
        elif tag == "tr":
            self.tables[-1].append([])
        elif tag in ("td", "th"):
            self.cell = ""

    def handle_endtag(self, tag):
        if tag in ("td", "th"):
            self.tables[-1][-1].append(self.cell.strip())
            self.cell = None

    def handle_data(self, data):
        if self.cell is not None:
            self.cell += data


def _range(text):
    """'[lo, hi]' with either side empty -> (lo, hi) as floats or None."""
    if not text:
        return None, None
    lo, hi = text.strip("[]").split(",")
    return as_value(lo.strip() or None), as_value(hi.strip() or None)


def _documentation(fmu):
    with zipfile.ZipFile(fmu) as archive:
        return archive.read("documentation/index.html").decode(), archive.read("resources/requirements.txt").decode()


def _descriptions(fmu):
    with zipfile.ZipFile(fmu) as archive:
        root = ET.fromstring(archive.read("modelDescription.xml"))
    return {v.get("name"): v.get("description") for v in root.iter("ScalarVariable")}


@pytest.mark.parametrize("name", sorted(COMPONENTS))
def test_the_fmus_documentation_lists_every_variable_as_its_model_description_declares_it(name, fmus):
    text, requirements = _documentation(fmus[name])
    ports = next(table for table in _Tables(text).tables if table[0][0] == "port")
    rows = {row[0]: row for row in ports[1:]}
    variables = declared(fmus[name])
    assert set(rows) == set(variables)
    for port, (causality, unit, low, high, start) in variables.items():
        _, kind, shown_unit, shown_start, shown_range, description = rows[port]
        assert kind.split()[0] == causality
        assert description == _descriptions(fmus[name])[port], port  # whole: a | in it ends no cell
        assert shown_unit == (unit or "-"), port
        assert _range(shown_range) == (low, high), port
        if causality != "output":  # a number as the table prints it, to 6 digits (%g)
            shown = as_value(shown_start.strip("'"))
            assert shown == (pytest.approx(start, rel=5e-6) if isinstance(start, float) else start), port
    assert "Default experiment" in text and "stop 1600 s, communication step 0.1 s" in text
    assert requirements.splitlines()[-1] in text  # this build's own requirements.txt
    assert "SEACOSIM_LIBPYTHON" in text and "SEACOSIM_PYTHON" in text  # how a host without Python finds one
    with zipfile.ZipFile(fmus[name]) as archive:  # the reference result it names is in it
        named = f"documentation/{name}_ref.csv"
        assert (named in text) == (named in archive.namelist())


def test_an_fmi3_fmu_carries_its_documentation_too(fmus3):
    text, _ = _documentation(fmus3["FourierHoming"])
    assert "<title>FourierHoming (FMI 3.0)</title>" in text and "<td><code>lambda</code></td>" in text
