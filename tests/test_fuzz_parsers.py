"""Seeded fuzzing of every parser a user's file or a peer's datagram reaches, with hypothesis:
SSD and SSV files (system folders), SSP archives, scenario YAML, optimise checkpoints, DCP PDUs
and .dcpx slave descriptions. Each input is either read or refused with the parser's own error
(the one the command line turns into one line and exit 2); any other exception is a defect.
2000 examples each, derandomised, so that a run is reproducible and a failure repeats."""

import io
import json
import shutil
import tempfile
import zipfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st
from lxml import etree

from seacosim.orchestration import dcp, dcpx
from seacosim.orchestration.homing import design
from seacosim.orchestration.scenario import load_scenario
from seacosim.orchestration.shipped import SYSTEMS
from seacosim.orchestration.system import SystemFileError, load_system

pytestmark = pytest.mark.slow
EXAMPLES = 2000
FUZZ = settings(max_examples=EXAMPLES, deadline=None, derandomize=True, database=None,
                suppress_health_check=list(HealthCheck))


def fuzz(strategy, check):
    """check(example) for EXAMPLES examples of `strategy` (and hypothesis's shrinking of a failure)."""
    count = 0

    @FUZZ
    @given(strategy)
    def run(example):
        nonlocal count
        count += 1
        check(example)

    run()
    assert count >= EXAMPLES

TEXT = st.one_of(st.text(st.characters(exclude_categories=("Cc", "Cs")), max_size=12), st.sampled_from(["", "nan", "inf", "-1", "1e308", "0", "1", "true", "Plant",
                                                         "x", "../x.fmu", "Controller", "0.05", "%", "km", "Real"]))


# ---- DCP 1.0 PDUs (the HIL wire codec) ----

def test_any_datagram_decodes_to_a_pdu_that_encodes_back_or_is_malformed():
    def check(datagram):
        try:
            message = dcp.decode(datagram)
        except dcp.Malformed:
            return
        assert dcp.encode(message) == datagram

    fuzz(st.one_of(st.binary(max_size=80), st.tuples(st.sampled_from([int(t) for t in dcp.PduType]),
                                                      st.binary(max_size=64)).map(lambda p: bytes([p[0]]) + p[1])),
         check)


_MAX = {"B": 0xFF, "H": 0xFFFF, "I": 0xFFFFFFFF, "Q": 2**64 - 1, "q": 2**63 - 1}


@st.composite
def valid_pdus(draw):
    type_id = draw(st.sampled_from(list(dcp.LAYOUTS)))
    fmt, names, has_payload = dcp.LAYOUTS[type_id]
    fields = {}
    for code, name in zip(_codes(fmt)[1:], names[1:]):
        enum = dcp._ENUMS.get(name)
        if enum is not None:
            fields[name] = draw(st.sampled_from(list(enum)))
        elif code == "16s":
            fields[name] = draw(st.binary(min_size=16, max_size=16))
        else:
            low = -(2**63) if code == "q" else 0
            fields[name] = draw(st.integers(low, _MAX[code]))
    return dcp.pdu(type_id, draw(st.binary(max_size=64)) if has_payload else b"", **fields)


def _codes(fmt):
    codes, k = [], 1  # after '<'
    while k < len(fmt):
        if fmt[k:k + 3] == "16s":
            codes.append("16s")
            k += 3
        else:
            codes.append(fmt[k])
            k += 1
    return codes


def test_every_pdu_round_trips():
    def check(message):
        assert dcp.decode(dcp.encode(message)) == message

    fuzz(valid_pdus(), check)


# ---- .dcpx slave descriptions ----

DCPX = (Path(__file__).resolve().parents[1] / "examples" / "dcp_endpoint.dcpx").read_text()


@st.composite
def edited_xml(draw, text):
    """`text` (XML) with a few attributes changed, deleted, elements dropped or repeated."""
    root = etree.fromstring(text.encode())
    elements = list(root.iter())
    for _ in range(draw(st.integers(1, 4))):
        element = draw(st.sampled_from(elements))
        action = draw(st.sampled_from(["set", "delete attribute", "drop", "repeat", "text"]))
        if action == "set" or (action == "delete attribute" and not element.attrib):
            element.set(draw(st.sampled_from(sorted(element.attrib) or ["name"])), draw(TEXT))
        elif action == "delete attribute":
            del element.attrib[draw(st.sampled_from(sorted(element.attrib)))]
        elif action in ("drop", "repeat") and element.getparent() is not None:
            parent = element.getparent()
            if action == "drop":
                parent.remove(element)
            else:
                parent.append(etree.fromstring(etree.tostring(element)))
            elements = list(root.iter())
        elif action == "text":
            element.text = draw(TEXT)
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8").decode()


def test_any_slave_description_is_read_or_refused():
    def check(text):
        try:
            dcpx.parse(text, "fuzzed.dcpx")
        except dcpx.DescriptionError:
            pass

    fuzz(st.one_of(edited_xml(DCPX), st.text(max_size=200)), check)


# ---- SSD and SSV files, SSP archives ----

@pytest.fixture(scope="module")
def system_folder(fmu_dir, tmp_path_factory):
    """medusa_fourier with absolute FMU paths, to be overwritten by each example."""
    folder = tmp_path_factory.mktemp("fuzz") / "medusa_fourier"
    shutil.copytree(SYSTEMS["medusa_fourier"], folder)
    ssd = folder / "SystemStructure.ssd"
    ssd.write_text(ssd.read_text().replace('source="resources/', f'source="{fmu_dir}/'))
    return folder


def _load_or_refuse(path, fmu_dir=None):
    try:
        system = load_system(path, fmu_dir)
    except SystemFileError:
        return
    system.close()


@pytest.mark.parametrize("file", ["SystemStructure.ssd", "chi0w.ssv", "fourier.ssv"])
def test_any_edited_system_file_is_read_or_refused(system_folder, file):
    original = (system_folder / file).read_text()

    def check(text):
        (system_folder / file).write_text(text)
        _load_or_refuse(system_folder)

    try:
        fuzz(edited_xml(original), check)
    finally:
        (system_folder / file).write_text(original)


@pytest.fixture(scope="module")
def archive_bytes(fmu_dir):
    """medusa_fourier as an .ssp archive (SSD, SSVs and FMUs), as bytes."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        for file in sorted(SYSTEMS["medusa_fourier"].iterdir()):
            archive.write(file, file.name)
        for fmu in ("MedusaPlant", "FourierHoming", "ThrusterPower"):
            archive.write(Path(fmu_dir) / f"{fmu}.fmu", f"resources/{fmu}.fmu")
    return buffer.getvalue()


def _damaged(draw, data):
    """`data` with a few bytes changed, half of them in its last 4 KiB (a zip's directory), and
    sometimes cut short."""
    data = bytearray(data)
    for _ in range(draw(st.integers(1, 6))):
        low = len(data) - 4096 if draw(st.booleans()) and len(data) > 4096 else 0
        at = draw(st.integers(low, len(data) - 1))
        data[at] = draw(st.integers(0, 255))
    if draw(st.integers(0, 9)) == 0:
        del data[draw(st.integers(1, len(data))):]
    return bytes(data)


def test_any_damaged_ssp_archive_is_read_or_refused(archive_bytes):
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "system.ssp"

        def check(data):
            path.write_bytes(_damaged(data.draw, archive_bytes))
            _load_or_refuse(path)

        fuzz(st.data(), check)


# ---- scenario YAML ----

KEYS = ["version", "seed", "events", "links", "time", "set", "override", "bias", "noise", "release", "value",
        "drop", "delay", "jitter", "duplicate", "reorder", "outage", "hold", "deadline", "failsafe", "Controller"]
SCALARS = st.one_of(st.none(), st.booleans(), st.integers(-2**40, 2**40), st.floats(allow_nan=True), TEXT)
VALUES = st.recursive(SCALARS, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(st.one_of(st.sampled_from(KEYS), TEXT), inner, max_size=4)),
    max_leaves=12)


def test_any_scenario_is_read_or_refused():
    def check(text):
        with tempfile.NamedTemporaryFile("wb", suffix=".yaml") as f:
            f.write(text if isinstance(text, bytes) else text.encode("utf-8", "surrogatepass"))
            f.flush()
            try:
                scenario = load_scenario(f.name)
            except SystemFileError:
                return
        assert all(np.isfinite(e.time) for e in scenario.events)

    documents = st.one_of(st.dictionaries(st.sampled_from(KEYS), VALUES, max_size=5).map(
        lambda d: {"version": 1, **d}), VALUES).map(lambda d: json.dumps(d, allow_nan=True))
    fuzz(documents | st.text(max_size=200) | st.binary(max_size=200), check)


# ---- optimise checkpoints ----

@pytest.fixture(scope="module")
def checkpoint_bytes(tmp_path_factory):
    checkpoint = tmp_path_factory.mktemp("ckpt") / "ga.npz"
    design.optimise(design.GASettings(lam=0.5, population=4, generations=1, n_ics=3), checkpoint=checkpoint,
                    progress=lambda _: None)
    return checkpoint.read_bytes()


ARRAYS = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-2**31, 2**31), TEXT).flatmap(
    lambda v: st.lists(st.just(v), max_size=50).map(np.array))


def test_any_damaged_checkpoint_is_resumed_or_refused(checkpoint_bytes):
    SETTINGS = design.GASettings(lam=0.5, population=4, generations=2, n_ics=3)
    names = list(design._ARRAYS)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "ga.npz"

        def check(data):
            if data.draw(st.booleans()):
                damaged = _damaged(data.draw, checkpoint_bytes)
            else:  # an array replaced by another of any shape, type and value
                with np.load(io.BytesIO(checkpoint_bytes)) as arrays:
                    changed = dict(arrays)
                changed[data.draw(st.sampled_from(names))] = data.draw(ARRAYS)
                if data.draw(st.booleans()):  # signed anew: the checks of the values must refuse it
                    try:
                        changed["digest"] = np.array(design._digest(changed))
                    except (TypeError, ValueError):  # an array the digest cannot take is refused unsigned
                        pass
                buffer = io.BytesIO()
                np.savez(buffer, **changed)
                damaged = buffer.getvalue()
            path.write_bytes(damaged)
            try:
                run = design._load(path, SETTINGS, None)
            except ValueError as error:
                assert str(error).startswith(f"checkpoint {path} ")
                return
            assert np.isfinite(run.algorithm.pop.get("F")).all()

        fuzz(st.data(), check)
