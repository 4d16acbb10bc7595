"""The master's end of one DCP 1.0 slave over UDP: its state machine driven through control
PDUs, its inputs and outputs exchanged as DAT PDUs.

`Session.start` takes a slave from ALIVE to RUNNING: STC_register with the description's uuid
and the operating mode; CFG_time_res with the communication step itself (or the slave's fixed
resolution, with CFG_steps a whole number of it); CFG_input and CFG_output for every port in the
order of the component's port map (data id 1 into the slave, 2 out of it); the network
information (the slave sends its outputs to this master's socket); STC_prepare, STC_configure,
the initial inputs, STC_initialize, STC_send_outputs (the initial outputs), STC_run twice
(SYNCHRONIZED, then RUNNING). Each control PDU is resent with its sequence id until answered:
a slave that got it but whose answer was lost answers again (ours) or refuses the repeat with
INVALID_SEQUENCE_ID expecting the next one (DCPLib), which counts as the answer.

A slave that restarts (its NTF_state_changed says ALIVE, or INF_state finds it there) is
started again the same way: `resync`.
"""

import ipaddress
import socket
import time
from fractions import Fraction

from seacosim.orchestration import dcp
from seacosim.orchestration.dcp import Error, OpMode, PduType as T, State as S
from seacosim.orchestration.dcp_slave import RECEIVE_BUFFER

INPUT_ID, OUTPUT_ID = 1, 2  # the data ids of the slave's inputs and outputs
RESEND = 0.2  # s before a control PDU without an answer is sent again
CONTROL_TIMEOUT = 5.0  # s a slave may take to answer a control PDU (an FMU's instantiation included)
BACKLOG = 256  # datagrams read past a deadline at most: a flood cannot hold the master there


class SessionError(RuntimeError):
    """A slave that refuses or does not answer what the master asks."""


def resolution(step_size, description):
    """(numerator, denominator, steps): the time resolution to configure and the steps of it in
    one communication step. A slave with a fixed resolution gets that one (the step must be a
    whole number of it); otherwise the step itself."""
    step = Fraction(step_size).limit_denominator(10 ** 9)
    if abs(float(step) - step_size) > 1e-12 * step_size:
        raise SessionError(f"step size {step_size} s is no fraction of whole numbers below 2**32")
    fixed = [r for r in description.resolutions if r.fixed]
    if not fixed:
        return step.numerator, step.denominator, 1
    res = Fraction(fixed[0].numerator, fixed[0].denominator)
    steps = step / res
    if steps.denominator != 1:
        raise SessionError(f"step size {step_size} s is not a whole number of the slave's fixed resolution "
                           f"{res.numerator}/{res.denominator} s")
    return res.numerator, res.denominator, int(steps)


class Session:
    """One slave, reached at `address` on a connected socket (so the kernel drops datagrams
    from anywhere else)."""

    def __init__(self, address, description, inputs, outputs, step_size, op_mode, *, dcp_id=1,
                 timeout=CONTROL_TIMEOUT):
        family = socket.AF_INET6 if ":" in address[0] else socket.AF_INET
        self.socket = socket.socket(family, socket.SOCK_DGRAM)
        self.socket.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RECEIVE_BUFFER)
        self.socket.connect(address)
        self.address, self.description, self.op_mode, self.dcp_id = address, description, op_mode, dcp_id
        self.timeout = timeout
        declared = {**description.by_name("Input"), **description.by_name("Output")}
        missing = [name for name in (*inputs, *outputs) if name not in declared]
        if missing:
            raise SessionError(f"the slave description of {description.name or address} has no variable "
                               f"{', '.join(missing)}")
        self.inputs = [declared[name] for name in inputs]
        self.outputs = [declared[name] for name in outputs]
        self.numerator, self.denominator, self.steps = resolution(step_size, description)
        self.seq = 0
        self.state = None  # as the slave's notifications and answers say
        self.data_seq = 0  # the next DAT_input_output sequence id
        self.newest = None  # (sequence id, values) of the newest output PDU
        self.received_outputs = 0
        self.restarted = False  # the slave said it is ALIVE: it must be started again
        self.heard = 0.0  # monotonic time of the slave's last PDU
        self.stats = {"nacks": 0, "resent": 0, "malformed": 0, "stale": 0}

    # -- control --

    def request(self, type_id, **fields):
        """Send a control PDU with the next sequence id and wait for its answer; returns the
        answering PDU (SessionError on a refusal or none in `timeout` s)."""
        self.seq = (self.seq + 1) % 65536
        if "state_id" in dcp.LAYOUTS[type_id][1]:
            fields["state_id"] = self.state
        datagram = dcp.encode(dcp.pdu(type_id, pdu_seq_id=self.seq, receiver=self.dcp_id, **fields))
        give_up = time.monotonic() + self.timeout
        while True:
            self.socket.send(datagram)
            answer = self.receive(until=min(give_up, time.monotonic() + RESEND), answer_to=self.seq)
            if answer is not None:
                break
            if time.monotonic() >= give_up:
                noise = f"; {self.stats['malformed']} datagrams that were no PDU of it came" \
                    if self.stats["malformed"] else " (is it running, at this address?)"
                raise SessionError(f"slave {_where(self.address)} did not answer {type_id.name} within "
                                   f"{self.timeout:g} s{noise}")
            self.stats["resent"] += 1
        if answer.type == T.RSP_nack and not (answer.error_code == Error.INVALID_SEQUENCE_ID
                                              and answer.exp_seq_id == (self.seq + 1) % 65536):
            self.stats["nacks"] += 1
            raise SessionError(f"slave {_where(self.address)} refused {type_id.name} in state "
                               f"{fields.get('state_id', self.state).name}: {answer.error_code.name}")
        return answer

    def wait_state(self, *states):
        give_up = time.monotonic() + self.timeout
        while self.state not in states:
            if time.monotonic() >= give_up:
                raise SessionError(f"slave {_where(self.address)} is in "
                                   f"{self.state.name if self.state is not None else 'no state'}"
                                   f", not {' or '.join(s.name for s in states)}, after {self.timeout:g} s")
            self.receive(until=give_up, state=states)

    def receive(self, until, answer_to=None, state=(), output=None):
        """Take the slave's PDUs until `until` (monotonic), or until the answer to request
        `answer_to`, a notification of one of `state`, or an output PDU with sequence id
        `output` or newer (newer: a slave that answered a repeated STC_send_outputs afresh has
        counted on; the socket takes the slave's datagrams only). Everything else received is
        noted on the way."""
        late = 0
        while late < BACKLOG:  # past `until`, what has come is still read: a master that does not wait sees it
            late += time.monotonic() >= until
            self.socket.settimeout(max(0.0, until - time.monotonic()))
            try:
                datagram = self.socket.recv(65536)
            except (TimeoutError, BlockingIOError):
                return None
            except OSError:  # ECONNREFUSED: nobody listens there (yet, or any more)
                time.sleep(min(0.01, max(0.0, until - time.monotonic())))
                continue
            try:
                pdu = dcp.decode(datagram)
            except dcp.Malformed:
                self.stats["malformed"] += 1
                continue
            self.heard = time.monotonic()
            if pdu.type == T.NTF_state_changed:
                self._note_state(pdu.state_id)
                if pdu.state_id in state:
                    return pdu
            elif pdu.type == T.DAT_input_output:
                if pdu.data_id != OUTPUT_ID or len(pdu.payload) != 8 * len(self.outputs):
                    self.stats["malformed"] += 1
                    continue
                ahead = None if self.newest is None else (pdu.pdu_seq_id - self.newest[0]) % 65536
                if ahead is not None and not 0 < ahead < 32768:
                    self.stats["stale"] += 1
                    continue
                self.newest = (pdu.pdu_seq_id, dcp.from_float64s(pdu.payload, len(self.outputs)))
                self.received_outputs += 1
                if output is not None and 0 <= (pdu.pdu_seq_id - output) % 65536 < 32768:
                    return pdu
            elif pdu.type in (T.RSP_ack, T.RSP_nack, T.RSP_state_ack, T.RSP_error_ack):
                if pdu.type == T.RSP_state_ack:
                    self._note_state(pdu.state_id)
                if pdu.resp_seq_id == answer_to:
                    return pdu
            else:
                self.stats["malformed"] += 1
        return None

    def _note_state(self, state):
        if state == S.ALIVE and self.state not in (None, S.ALIVE):
            self.restarted = True
        self.state = state

    # -- the run --

    def start(self, initial_inputs, start_time=0, register_timeout=None):
        """ALIVE to RUNNING, the slave's initial outputs read on the way; `start_time` (Unix s,
        SRT and HRT): when the slave's first running step is due; `register_timeout`: the
        time STC_register may take (default `timeout`, as every other request)."""
        self.restarted, self.state, self.newest = False, S.ALIVE, None
        timeout, self.timeout = self.timeout, register_timeout or self.timeout
        try:
            self.request(T.STC_register, slave_uuid=self.description.uuid.bytes, op_mode=self.op_mode,
                         major_version=dcp.MAJOR_VERSION, minor_version=dcp.MINOR_VERSION)
            self.wait_state(S.CONFIGURATION)
        finally:
            self.timeout = timeout
        local_host, local_port = self.socket.getsockname()[:2]
        ip = int(ipaddress.IPv4Address(local_host)) if self.socket.family == socket.AF_INET else 0
        slave_ip = int(ipaddress.IPv4Address(self.address[0])) if self.socket.family == socket.AF_INET else 0
        self.request(T.CFG_time_res, numerator=self.numerator, denominator=self.denominator)
        self.request(T.CFG_steps, steps=self.steps, data_id=OUTPUT_ID)
        for data_id in (INPUT_ID, OUTPUT_ID) if self.inputs else (OUTPUT_ID,):  # DCPLib wants one for each
            self.request(T.CFG_scope, data_id=data_id, scope=0)
        for pos, variable in enumerate(self.inputs):
            self.request(T.CFG_input, data_id=INPUT_ID, pos=pos, target_vr=variable.value_reference,
                         source_data_type=dcp.DataType.float64)
        for pos, variable in enumerate(self.outputs):
            self.request(T.CFG_output, data_id=OUTPUT_ID, pos=pos, source_vr=variable.value_reference)
        if self.inputs:
            self.request(T.CFG_source_network_information, data_id=INPUT_ID,
                         transport_protocol=dcp.TransportProtocol.UDP_IPv4, port=self.address[1], ip_address=slave_ip)
        self.request(T.CFG_target_network_information, data_id=OUTPUT_ID,
                     transport_protocol=dcp.TransportProtocol.UDP_IPv4, port=local_port, ip_address=ip)
        for type_id, settled in ((T.STC_prepare, S.PREPARED), (T.STC_configure, S.CONFIGURED)):
            self.request(type_id)
            self.wait_state(settled)
        self.send_inputs(initial_inputs)
        self.request(T.STC_initialize)
        self.wait_state(S.INITIALIZED)
        first = self.next_output_seq()
        self.request(T.STC_send_outputs)
        if self.outputs and self.receive(time.monotonic() + self.timeout, output=first) is None:
            raise SessionError(f"slave {_where(self.address)} sent no initial outputs")
        self.wait_state(S.CONFIGURED)
        self.request(T.STC_run, start_time=0)
        self.wait_state(S.SYNCHRONIZED)
        self.request(T.STC_run, start_time=int(start_time) if self.op_mode != OpMode.NRT else 0)
        self.wait_state(S.RUNNING)
        return self.newest[1] if self.outputs else []

    def send_inputs(self, values, send=None):
        """The inputs as the next DAT PDU, through `send(datagram)` (default: straight out)."""
        if not self.inputs:
            return
        datagram = dcp.encode(dcp.pdu(T.DAT_input_output, dcp.float64s(values), pdu_seq_id=self.data_seq,
                                      data_id=INPUT_ID))
        self.data_seq = (self.data_seq + 1) % 65536
        (send or self.socket.send)(datagram)

    def do_step(self, steps, send=None):
        """NRT: STC_do_step for `steps` communication steps (not waited for)."""
        self.seq = (self.seq + 1) % 65536
        steps = min(steps * self.steps, self.description.max_steps or steps * self.steps)  # its maxSteps at most
        datagram = dcp.encode(dcp.pdu(T.STC_do_step, pdu_seq_id=self.seq, receiver=self.dcp_id,
                                      state_id=self.state, steps=steps))
        self.step_seq, self.step_sent = self.seq, datagram
        (send or self.socket.send)(datagram)

    def next_output_seq(self):
        """The sequence id the slave's next output PDU will carry."""
        return 0 if self.newest is None else (self.newest[0] + 1) % 65536

    def send_outputs(self):
        """NRT: STC_send_outputs of a slave in COMPUTED (not waited for); returns the datagram."""
        self.seq = (self.seq + 1) % 65536
        datagram = dcp.encode(dcp.pdu(T.STC_send_outputs, pdu_seq_id=self.seq, receiver=self.dcp_id,
                                      state_id=S.COMPUTED))
        self.socket.send(datagram)
        return datagram

    def stop(self):
        """STOPPED, then ALIVE; the slave's silence is no error here (the run is over)."""
        try:
            self.timeout = min(self.timeout, 1.0)
            if self.state in (S.COMPUTING, S.SENDING_D):  # the notification of where it settles may be on its way
                self.receive(time.monotonic() + 0.1, state=(S.COMPUTED, S.RUNNING, S.ERROR_RESOLVED, S.ALIVE))
            if self.state not in (S.ALIVE, None):
                if self.state not in (S.STOPPED, S.ERROR_RESOLVED):
                    self.request(T.STC_stop)
                    self.wait_state(S.STOPPED)
                self.request(T.STC_deregister)
        except SessionError:
            pass
        finally:
            self.socket.close()


def _where(address):
    host, port = address[:2]
    return f"[{host}]:{port}" if ":" in host else f"{host}:{port}"
