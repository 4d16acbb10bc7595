"""The DCP slave of `seacosim serve`, driven PDU by PDU over loopback: the state machine's path
from ALIVE to RUNNING and back, its answers to what a state does not allow, sequence ids,
PDUs from third parties, and its slave description."""

import socket
import time

import numpy as np
import pytest

from seacosim.orchestration import dcp, dcpx
from seacosim.orchestration.dcp import DataType, Error, OpMode, PduType as T, State as S, TransportProtocol
from seacosim.orchestration.dcp_slave import Slave
from seacosim.orchestration.instance import Instance
from seacosim.orchestration.serve import served_component


class Master:
    """A socket that sends the slave PDUs and hands each to the slave, then collects the answers."""

    def __init__(self, slave):
        self.slave = slave
        self.socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.socket.bind(("127.0.0.1", 0))
        self.socket.settimeout(0.2)
        self.seq = 0

    @property
    def address(self):
        return self.socket.getsockname()

    def send(self, type_id, payload=b"", seq=None, receiver=1, **fields):
        if type_id < T.RSP_ack:
            self.seq = self.seq + 1 if seq is None else seq
            fields = {"pdu_seq_id": self.seq, "receiver": receiver, **fields}
        if "state_id" in dcp.LAYOUTS[type_id][1] and "state_id" not in fields:
            fields["state_id"] = self.slave.state
        return self.raw(dcp.encode(dcp.pdu(type_id, payload, **fields)))

    def raw(self, datagram):
        self.socket.sendto(datagram, self.slave.socket.getsockname())
        received, sender = self.slave.socket.recvfrom(65536)
        self.slave.handle(received, sender[:2])
        return self.answers()

    def answers(self):
        got = []
        self.socket.settimeout(0.05)
        while True:
            try:
                got.append(dcp.decode(self.socket.recv(65536)))
            except TimeoutError:
                return got


@pytest.fixture
def slave(fmu_dir):
    with served_component("medusa_fourier.Controller", fmu_dir) as (component, start, _):
        served = Slave(component, ("127.0.0.1", 0), start_time=start)
        yield served
        served.close()


def register(master, op_mode=OpMode.NRT):
    return master.send(T.STC_register, slave_uuid=master.slave.description.uuid.bytes, op_mode=op_mode,
                       major_version=1, minor_version=0, seq=0)


def configure(master, step=(1, 10)):
    slave = master.slave
    vrs = {v.name: v.value_reference for v in slave.description.variables}
    for pdu in [dict(type_id=T.CFG_time_res, numerator=step[0], denominator=step[1]),
                *[dict(type_id=T.CFG_input, data_id=1, pos=i, target_vr=vrs[n], source_data_type=DataType.float64)
                  for i, n in enumerate(("x", "y", "psi"))],
                *[dict(type_id=T.CFG_output, data_id=2, pos=i, source_vr=vrs[n])
                  for i, n in enumerate(("a_port", "a_starboard"))],
                dict(type_id=T.CFG_target_network_information, data_id=2, transport_protocol=TransportProtocol.UDP_IPv4,
                     port=master.address[1], ip_address=0x7F000001)]:
        assert [a.type for a in master.send(**pdu)] == [T.RSP_ack]


def states(answers):
    return [a.state_id for a in answers if a.type == T.NTF_state_changed]


def outputs(answers):
    return [dcp.from_float64s(a.payload, 2) for a in answers if a.type == T.DAT_input_output]


def test_nrt_from_alive_to_running_and_back_gives_the_fmus_outputs(slave, fmu_dir):
    master = Master(slave)
    answers = register(master)
    assert [a.type for a in answers] == [T.RSP_ack, T.NTF_state_changed] and states(answers) == [S.CONFIGURATION]
    configure(master)
    assert states(master.send(T.STC_prepare)) == [S.PREPARING, S.PREPARED]
    assert states(master.send(T.STC_configure)) == [S.CONFIGURING, S.CONFIGURED]
    inputs = [[-86.0, -19.0, 1.5708], [-85.5, -18.7, 1.52], [-85.1, -18.2, 1.47]]
    assert master.send(T.DAT_input_output, dcp.float64s(inputs[0]), pdu_seq_id=0, data_id=1) == []
    assert states(master.send(T.STC_initialize)) == [S.INITIALIZING, S.INITIALIZED]
    answers = master.send(T.STC_send_outputs)
    assert states(answers) == [S.SENDING_I, S.CONFIGURED] and len(outputs(answers)) == 1
    got = outputs(answers)
    assert states(master.send(T.STC_run, start_time=0)) == [S.SYNCHRONIZING, S.SYNCHRONIZED]
    assert states(master.send(T.STC_run, start_time=0)) == [S.RUNNING]
    for k, values in enumerate(inputs[1:], start=1):
        master.send(T.DAT_input_output, dcp.float64s(values), pdu_seq_id=k, data_id=1)
        assert states(master.send(T.STC_do_step, steps=1)) == [S.COMPUTING, S.COMPUTED]
        answers = master.send(T.STC_send_outputs)
        assert states(answers) == [S.SENDING_D, S.RUNNING]
        got += outputs(answers)
    # the same FMU in process, from the same inputs
    with served_component("medusa_fourier.Controller", fmu_dir) as (component, start, _):
        fmu = Instance(component)
        try:
            fmu.fmu.setupExperiment(startTime=start)
            fmu.fmu.enterInitializationMode()
            fmu.set(list(component.parameters), list(component.parameters.values()))
            fmu.set(["x", "y", "psi"], inputs[0])
            fmu.fmu.exitInitializationMode()
            expected = [[fmu.get_outputs()[n] for n in ("a_port", "a_starboard")]]
            for k, values in enumerate(inputs[1:]):
                fmu.set(["x", "y", "psi"], values)
                fmu.fmu.doStep(currentCommunicationPoint=start + k * 0.1, communicationStepSize=0.1)
                expected.append([fmu.get_outputs()[n] for n in ("a_port", "a_starboard")])
        finally:
            fmu.free()
    assert np.array_equal(got, expected)
    assert states(master.send(T.STC_stop)) == [S.STOPPING, S.STOPPED]
    assert states(master.send(T.STC_deregister)) == [S.ALIVE]
    assert slave.master is None and slave.stats["sessions"] == 1 and slave.stats["steps"] == 2


def test_sequence_ids_a_repeat_is_answered_again_a_gap_refused(slave):
    master = Master(slave)
    register(master)
    configure(master)
    before = master.seq
    repeat = master.send(T.CFG_time_res, numerator=1, denominator=10, seq=before)  # the last PDU again
    assert [a.type for a in repeat] == [T.RSP_ack] and repeat[0].resp_seq_id == before
    gap = master.send(T.CFG_time_res, numerator=1, denominator=20, seq=before + 5)
    assert [(a.type, a.error_code, a.exp_seq_id) for a in gap] == [(T.RSP_nack, Error.INVALID_SEQUENCE_ID, before + 1)]
    assert slave.config.resolution == pytest.approx(0.1)  # neither was carried out again
    assert states(master.send(T.STC_prepare, seq=before + 1)) == [S.PREPARING, S.PREPARED]


@pytest.mark.parametrize("setup, pdu, error", [
    ("configuration", dict(type_id=T.STC_configure, state_id=S.CONFIGURATION), Error.PROTOCOL_ERROR_PDU_NOT_ALLOWED_IN_THIS_STATE),
    ("configuration", dict(type_id=T.STC_prepare, state_id=S.PREPARED), Error.INVALID_STATE_ID),
    ("configuration", dict(type_id=T.CFG_input, data_id=1, pos=0, target_vr=999, source_data_type=DataType.float64),
     Error.INVALID_VALUE_REFERENCE),
    ("configuration", dict(type_id=T.CFG_input, data_id=1, pos=0, target_vr=-1, source_data_type=DataType.string),
     Error.INVALID_VALUE_REFERENCE),
    ("configuration", dict(type_id=T.CFG_time_res, numerator=0, denominator=10), Error.INVALID_TIME_RESOLUTION),
    ("configuration", dict(type_id=T.CFG_logging, log_category=1, log_level=3, log_mode=1), Error.NOT_SUPPORTED_PDU),
    ("configuration", dict(type_id=T.CFG_target_network_information, data_id=2,
                           transport_protocol=TransportProtocol.TCP_IPv4, port=1, ip_address=0),
     Error.NOT_SUPPORTED_TRANSPORT_PROTOCOL),
    ("configuration", dict(type_id=T.STC_prepare), Error.INCOMPLETE_CONFIG_TIME_RESOLUTION),
    ("gap", dict(type_id=T.STC_prepare), Error.INCOMPLETE_CONFIG_GAP_INPUT_POS),
    ("no target", dict(type_id=T.STC_prepare), Error.INCOMPLETE_CONFIG_NW_INFO_OUTPUT),
    ("srt running", dict(type_id=T.STC_do_step, steps=1), Error.NOT_SUPPORTED_PDU),
    ("nrt running", dict(type_id=T.STC_do_step, steps=1001), Error.INVALID_STEPS),  # past its maxSteps
    ("srt", dict(type_id=T.CFG_time_res, numerator=1, denominator=2**32 - 1), Error.INVALID_TIME_RESOLUTION),
    ("configuration", dict(type_id=T.CFG_target_network_information, data_id=2,
                           transport_protocol=TransportProtocol.UDP_IPv4, port=0, ip_address=0x7F000001),
     Error.INVALID_NETWORK_INFORMATION),
    ("configuration", dict(type_id=T.CFG_target_network_information, data_id=2,
                           transport_protocol=TransportProtocol.UDP_IPv4, port=5000, ip_address=0xFFFFFFFF),
     Error.INVALID_NETWORK_INFORMATION),
    ("alive", dict(type_id=T.STC_register, seq=0, state_id=S.ALIVE, slave_uuid=bytes(16), op_mode=OpMode.NRT,
                   major_version=1, minor_version=0), Error.INVALID_UUID),
])
def test_what_a_state_does_not_allow_is_refused_with_its_error(slave, setup, pdu, error):
    master = Master(slave)
    if setup != "alive":
        register(master, OpMode.SRT if setup.startswith("srt") else OpMode.NRT)
    if setup == "gap":
        master.send(T.CFG_time_res, numerator=1, denominator=10)
        vr = slave.description.by_name("Input")["y"].value_reference
        master.send(T.CFG_input, data_id=1, pos=1, target_vr=vr, source_data_type=DataType.float64)
    elif setup == "no target":
        master.send(T.CFG_time_res, numerator=1, denominator=10)
        master.send(T.CFG_output, data_id=2, pos=0, source_vr=slave.description.by_name("Output")["a_port"].value_reference)
    elif setup.endswith("running"):
        configure(master)
        for type_id in (T.STC_prepare, T.STC_configure):
            master.send(type_id)
        master.send(T.STC_run, start_time=0)
    if pdu.get("target_vr") == -1:
        pdu["target_vr"] = slave.description.by_name("Output")["a_port"].value_reference  # an output, not an input
    state = slave.state
    answers = master.send(**pdu)
    assert [(a.type, a.error_code) for a in answers] == [(T.RSP_nack, error)]
    assert slave.state == state


def test_pdus_from_anyone_but_the_master_are_counted_and_ignored(slave):
    master, other = Master(slave), Master(slave)
    register(master)
    configure(master)
    # the master's own receiver id and next sequence id, from another port: ignored, unanswered
    other.seq = master.seq
    assert other.send(T.STC_prepare, state_id=S.CONFIGURATION) == []
    assert other.send(T.STC_register, seq=0, state_id=S.ALIVE, slave_uuid=slave.description.uuid.bytes,
                      op_mode=OpMode.NRT, major_version=1, minor_version=0) == []
    assert other.send(T.DAT_input_output, dcp.float64s([1.0, 2.0, 3.0]), pdu_seq_id=60000, data_id=1) == []
    assert master.send(T.CFG_clear, receiver=7) == []  # the master's address, another slave id
    assert slave.stats["foreign"] == 4 and slave.state == S.CONFIGURATION and slave.inputs == {}
    for datagram in (b"", b"\x55", b"\xb0\x01\x00\x01", bytes([0x03, 1, 0])):
        assert master.raw(datagram) == []
    assert slave.stats["malformed"] == 4
    master.seq -= 1  # the clear from another slave id was not counted: the next PDU follows the last one
    assert states(master.send(T.STC_prepare)) == [S.PREPARING, S.PREPARED]


def test_with_a_master_host_only_it_may_start_a_session(slave):
    slave.master_host = "127.0.0.2"
    assert register(Master(slave)) == [] and slave.state == S.ALIVE and slave.stats["foreign"] == 1
    slave.master_host = "127.0.0.1"
    assert states(register(Master(slave))) == [S.CONFIGURATION]


def test_an_older_data_pdu_is_stale_and_dropped(slave):
    master = Master(slave)
    register(master)
    configure(master)
    for type_id in (T.STC_prepare, T.STC_configure):
        master.send(type_id)
    master.send(T.DAT_input_output, dcp.float64s([1.0, 2.0, 3.0]), pdu_seq_id=10, data_id=1)
    master.send(T.DAT_input_output, dcp.float64s([9.0, 9.0, 9.0]), pdu_seq_id=9, data_id=1)
    master.send(T.DAT_input_output, dcp.float64s([9.0, 9.0]), pdu_seq_id=11, data_id=1)  # one value short
    assert slave.inputs == {"x": 1.0, "y": 2.0, "psi": 3.0}
    assert (slave.stats["stale"], slave.stats["malformed"]) == (1, 1)
    master.send(T.DAT_input_output, dcp.float64s([4.0, 5.0, 6.0]), pdu_seq_id=3, data_id=1)  # 10 -> 3: wrapped past
    assert slave.inputs["x"] == 1.0
    master.send(T.DAT_input_output, dcp.float64s([4.0, 5.0, 6.0]), pdu_seq_id=(10 + 30000) % 65536, data_id=1)
    assert slave.inputs["x"] == 4.0


def test_a_quiet_master_loses_its_session(slave):
    slave.idle = 0.05
    master = Master(slave)
    assert [a.type for a in master.send(T.INF_state, seq=0)] == [T.RSP_state_ack]  # anyone may ask an idle slave
    assert slave.stats["queries"] == 1
    register(master)
    time.sleep(0.1)
    slave.tick()
    assert slave.state == S.ALIVE and slave.master is None
    assert [a.type for a in register(Master(slave))] == [T.RSP_ack, T.NTF_state_changed]  # anyone may start anew


def test_hard_real_time_late_step_is_an_error_and_reset_recovers(slave):
    master = Master(slave)
    register(master, OpMode.HRT)
    configure(master, step=(1, 1000))  # a 1 ms period
    for type_id in (T.STC_prepare, T.STC_configure):
        master.send(type_id)
    master.send(T.STC_run, start_time=0)
    master.send(T.STC_run, start_time=0)
    assert slave.state == S.RUNNING
    time.sleep(0.01)  # ten periods with no step
    slave.tick()
    assert states(master.answers()) == [S.ERROR_HANDLING, S.ERROR_RESOLVED]
    assert slave.stats["overruns"] == 1 and slave.next_step is None
    assert [(a.type, a.error_code) for a in master.send(T.INF_error)] == [(T.RSP_error_ack, Error.PROTOCOL_ERROR_GENERIC)]
    assert states(master.send(T.STC_reset)) == [S.CONFIGURATION] and slave.instance is None


def test_the_slave_description_declares_the_fmus_ports(slave, tmp_path):
    description = dcpx.parse(slave.description_text, "served")
    assert description.name == "Controller" and description.op_modes == {OpMode.HRT, OpMode.SRT, OpMode.NRT}
    assert description.control == slave.socket.getsockname()[:2]
    model = slave.component.model
    assert description.uuid == dcpx.slave_uuid(model)
    by_name = {v.name: v for v in model.modelVariables}
    assert [v.name for v in description.variables if v.causality == "Input"] == ["x", "y", "psi"]
    assert [v.name for v in description.variables if v.causality == "Output"] == ["a_port", "a_starboard"]
    assert all(v.value_reference == by_name[v.name].valueReference for v in description.variables)
    assert {v.type for v in description.variables if v.causality != "Parameter"} == {"Float64"}
    path = tmp_path / "x.dcpx"
    path.write_text(slave.description_text.replace('dcpMajorVersion="1"', 'dcpMajorVersion="2"'))
    with pytest.raises(dcpx.DescriptionError, match="DCP version 2.0, this master speaks 1.0"):
        dcpx.read(path)
    path.write_text("<fmiModelDescription/>")
    with pytest.raises(dcpx.DescriptionError, match="the root element is <fmiModelDescription>"):
        dcpx.read(path)
    for start in ("abc", "nan"):  # a master sends an input's start value as its first
        path.write_text(slave.description_text.replace('start="0"', f'start="{start}"', 1))
        with pytest.raises(dcpx.DescriptionError) as refused:
            dcpx.read(path)
        assert str(refused.value) == f"{path}: variable x: start '{start}' is not a finite number"
