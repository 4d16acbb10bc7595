"""A DCP slave in plain Python (standard library only): what a hardware-side developer writes
to put a controller in the loop of
`seacosim hil --remote Controller=dcp+udp://HOST:PORT --dcpx Controller=examples/dcp_endpoint.dcpx`.

    python dcp_endpoint.py HOST PORT     (PORT 0: a free one; the address is printed)

It speaks DCP 1.0 over UDP (docs/guide/hil-dcp.md), in NRT (a step per STC_do_step) and SRT (a step
per time resolution on its own clock), and takes what the slave description next to it
declares: inputs x, y, psi (value references 1-3), outputs a_port, a_starboard (4, 5). It is a
sketch of the state machine a master drives, not all of it: every request gets RSP_ack and the
state it leads to, in order, and a repeated request (the same sequence id: its answer was
lost) the same answer again; a full slave also refuses what its state does not allow
(`seacosim serve` does). Its inputs start at the start values the .dcpx declares (the plant's
x0, y0, psi0 in the shipped systems) until the master sends any. Its law, a bearing-gated
pulse of the one working thruster (the form of the paper's switching law, eqs. 35-36), is
simple and homes the vehicle from there within 5 m of the origin in about 1200 s.
"""

import math
import socket
import struct
import sys
import time

UUID = bytes.fromhex("5eac0510dcf24e1a9f5e0d1e0c0a1b2c")  # as dcp_endpoint.dcpx declares it
INPUT_VRS, OUTPUT_VRS = (1, 2, 3), (4, 5)
START = [70.26, 70.26, 5.14]  # x, y, psi before the first inputs, as dcp_endpoint.dcpx declares them
ALIVE, CONFIGURATION, PREPARING, PREPARED, CONFIGURING, CONFIGURED, INITIALIZING, INITIALIZED, SENDING_I, \
    SYNCHRONIZING, SYNCHRONIZED, RUNNING, COMPUTING, COMPUTED, SENDING_D, STOPPING, STOPPED = range(17)
NRT = 2


def law(x, y, psi):
    """(a_port, a_starboard) in percent. The portside thruster alone also turns the vehicle (to
    port), so it circles: slowly (20 %) while the origin lies from 60 degrees to starboard round
    to 120 degrees to port of the bow, where going ahead brings it closer; fast (60 %, the
    plant's a_max) through the rest of the circle."""
    bearing = math.atan2(-y, -x) - psi  # of the origin, from the bow, positive to port
    return (20.0 if math.sin(bearing + math.pi / 3) > 0 else 60.0), 0.0


class Slave:
    def __init__(self, sock):
        self.sock, self.state, self.master, self.mode = sock, ALIVE, None, NRT
        self.inputs, self.order, self.outputs, self.target = list(START), {}, {}, None
        self.period, self.next_step, self.seq = 0.1, None, 0
        self.last_seq, self.answer = None, []  # the last request's sequence id and the datagrams answering it

    def send(self, datagram, address):
        """Send, and keep it as part of the answer to the last request, for a repeat of it."""
        self.sock.sendto(datagram, address)
        self.answer.append((datagram, address))

    def notify(self, *states):
        for state in states:
            self.state = state
            self.send(bytes([0xE0, 1, state]), self.master)

    def send_outputs(self, send):
        values = law(*self.inputs)
        payload = b"".join(struct.pack("<d", values[OUTPUT_VRS.index(self.outputs[p])]) for p in range(len(self.outputs)))
        send(struct.pack("<BHH", 0xF0, self.seq, 2) + payload, self.target)
        self.seq = (self.seq + 1) % 65536

    def handle(self, pdu, sender):
        kind = pdu[0]
        if kind == 0xF0 and len(pdu) == 5 + 8 * len(self.order):  # DAT_input_output: the inputs
            for pos, value in enumerate(struct.unpack_from(f"<{len(self.order)}d", pdu, 5)):
                self.inputs[INPUT_VRS.index(self.order[pos])] = value
            return
        if not 0x01 <= kind <= 0x82 or len(pdu) < 4 or (self.master and sender != self.master):
            return  # responses, unknown PDUs, other senders: dropped
        seq = struct.unpack_from("<H", pdu, 1)[0]
        if kind == 0x01:  # STC_register
            if len(pdu) != 24 or pdu[5:21] != UUID:
                return
            self.master, self.mode = sender, pdu[21]
        if seq == self.last_seq and kind != 0x01:  # a repeat: its answer was lost, so it goes again, unchanged
            for datagram, address in self.answer:
                self.sock.sendto(datagram, address)
            return
        self.last_seq, self.answer = seq, []
        self.send(struct.pack("<BHB", 0xB0, seq, 1), sender)  # RSP_ack
        if kind == 0x01:
            self.notify(CONFIGURATION)
        elif kind == 0x20:  # CFG_time_res
            numerator, denominator = struct.unpack_from("<II", pdu, 4)
            self.period = numerator / denominator
        elif kind == 0x22:  # CFG_input: data id, pos, target value reference
            _, pos, vr = struct.unpack_from("<HHQ", pdu, 4)
            self.order[pos] = vr
        elif kind == 0x23:  # CFG_output
            _, pos, vr = struct.unpack_from("<HHQ", pdu, 4)
            self.outputs[pos] = vr
        elif kind == 0x25:  # CFG_target_network_information: where the outputs go
            port, ip = struct.unpack_from("<HI", pdu, 7)
            self.target = (socket.inet_ntoa(struct.pack(">I", ip)) if ip else sender[0], port)
        elif kind == 0x03:
            self.notify(PREPARING, PREPARED)
        elif kind == 0x04:
            self.notify(CONFIGURING, CONFIGURED)
        elif kind == 0x05:
            self.notify(INITIALIZING, INITIALIZED)
        elif kind == 0x08:  # STC_send_outputs
            initial = self.state == INITIALIZED
            self.notify(SENDING_I if initial else SENDING_D)
            self.send_outputs(self.send)
            self.notify(CONFIGURED if initial else RUNNING)
        elif kind == 0x06:  # STC_run: its start time in Unix seconds (SRT)
            (start,) = struct.unpack_from("<q", pdu, 5)
            if self.mode != NRT:
                self.next_step = time.monotonic() + max(0.0, start - time.time())
            self.notify(SYNCHRONIZING, SYNCHRONIZED) if self.state == CONFIGURED else self.notify(RUNNING)
        elif kind == 0x07:  # STC_do_step: the law is memoryless, so computing is sending's work
            self.notify(COMPUTING, COMPUTED)
        elif kind == 0x09:
            self.next_step = None
            self.notify(STOPPING, STOPPED)
        elif kind == 0x02:  # STC_deregister
            self.notify(ALIVE)
            self.master = None

    def tick(self):
        """SRT: the outputs once a period, on the clock."""
        while self.next_step is not None and time.monotonic() >= self.next_step:
            self.next_step += self.period
            if self.state == RUNNING:  # no request's answer: not kept for a repeat
                self.send_outputs(self.sock.sendto)


def main(host, port):
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind((host, port))
    print(f"endpoint listening on dcp+udp://{host}:{sock.getsockname()[1]}", flush=True)
    slave = Slave(sock)
    while True:
        sock.settimeout(None if slave.next_step is None else max(0.0, slave.next_step - time.monotonic()))
        try:
            pdu, sender = sock.recvfrom(65536)
            if pdu:
                slave.handle(pdu, sender)
        except TimeoutError:
            pass
        slave.tick()


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]))
