"""The UDP wire format between the master and a remote component (version 1).

Every packet is a 28-byte header and then float64 values, all little-endian:

    offset  size  field
    0       4     magic b"SCSM"
    4       2     version (1)
    6       2     kind: 1 INIT (master -> endpoint: start a run at `time`), 2 INPUTS (master ->
                  endpoint: the component's inputs at `time`; step from `time` by `step`),
                  3 OUTPUTS (endpoint -> master: the outputs at `time`), 4 BYE (master ->
                  endpoint: the run is over)
    8       4     sequence number: INIT 0, the INPUTS of step i carry i + 1, an OUTPUTS packet
                  the number of the packet it answers
    12      8     simulation time (s)
    20      8     communication step (s)
    28      8 n   values: the component's Real inputs (INPUTS) or outputs (OUTPUTS), in the
                  order of its port map; INIT and BYE carry none

The port map (`port_map`, written by `seacosim serve --port-map` and `seacosim hil --port-map`)
lists the inputs and outputs in that order: every Real input and output of the FMU, in the
order of its modelDescription. An endpoint answers INIT with the outputs at the start time and
each INPUTS packet, after stepping, with the outputs at time + step.
"""

import struct

from seacosim.orchestration.system import value_type

MAGIC = b"SCSM"
VERSION = 1
INIT, INPUTS, OUTPUTS, BYE = 1, 2, 3, 4
HEADER = struct.Struct("<4sHHIdd")


class Malformed(ValueError):
    """A packet that is not version 1 of this format, or has the wrong number of values."""


def port_map(model, component=None):
    """{version, component, inputs, outputs} of an fmpy ModelDescription."""
    reals = [v for v in model.modelVariables if value_type(v) == "Real"]
    return {"version": VERSION, "component": component or model.modelName,
            "inputs": [v.name for v in reals if v.causality == "input"],
            "outputs": [v.name for v in reals if v.causality == "output"]}


def encode(kind, sequence, time, step=0.0, values=()):
    return HEADER.pack(MAGIC, VERSION, kind, sequence, time, step) + struct.pack(f"<{len(values)}d", *values)


def decode(packet, counts):
    """(kind, sequence, time, step, values) of a packet; `counts` maps each acceptable kind to its
    number of values. Raises Malformed."""
    if len(packet) < HEADER.size:
        raise Malformed(f"{len(packet)} bytes, shorter than the {HEADER.size}-byte header")
    magic, version, kind, sequence, time, step = HEADER.unpack_from(packet)
    if magic != MAGIC or version != VERSION:
        raise Malformed(f"magic {magic!r} version {version}, expected {MAGIC!r} version {VERSION}")
    if kind not in counts:
        raise Malformed(f"kind {kind} is not expected here")
    n = (len(packet) - HEADER.size) // 8
    if (len(packet) - HEADER.size) % 8 or n != counts[kind]:
        raise Malformed(f"{len(packet) - HEADER.size} bytes of values, expected {counts[kind]} float64")
    return kind, sequence, time, step, list(struct.unpack_from(f"<{n}d", packet, HEADER.size))


def parse_address(text):
    """(host, port) of udp://HOST:PORT; ValueError naming the address otherwise."""
    host, sep, port = text.removeprefix("udp://").rpartition(":")
    if not text.startswith("udp://") or not sep or not host or not port.isdigit() or not 0 <= int(port) <= 65535:
        raise ValueError(f"address {text!r} is not udp://HOST:PORT")
    return host.strip("[]"), int(port)
