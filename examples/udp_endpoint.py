"""A remote component in plain Python (standard library only): what a hardware-side developer
writes to put a controller in the loop of `seacosim hil --remote Controller=udp://HOST:PORT`.

    python udp_endpoint.py HOST PORT     (PORT 0: a free one; the address is printed)

It speaks version 1 of seacosim's wire format (README, "HIL runs"): a 28-byte little-endian
header (magic, version, kind, sequence, time, step) and float64 values in port-map order.
This endpoint is the homing controller's side: inputs x, y, psi; outputs a_port, a_starboard.
Its law is a simple one (steer the bearing to the origin with the portside thruster only), to
show the protocol, not the paper's controller.
"""

import math
import socket
import struct
import sys

HEADER = struct.Struct("<4sHHIdd")  # magic, version, kind, sequence, time, step
MAGIC, VERSION = b"SCSM", 1
INIT, INPUTS, OUTPUTS, BYE = 1, 2, 3, 4
N_INPUTS = 3  # x, y, psi: the port map's inputs, in its order


def law(x, y, psi):
    """(a_port, a_starboard) in percent: turn towards the origin, forward thrust when facing it."""
    bearing = math.atan2(-y, -x) - psi
    bearing = math.atan2(math.sin(bearing), math.cos(bearing))
    return max(-60.0, min(60.0, 40.0 + 30.0 * bearing)), 0.0


def answer(sock, sender, sequence, time, outputs):
    sock.sendto(HEADER.pack(MAGIC, VERSION, OUTPUTS, sequence, time, 0.0) + struct.pack("<2d", *outputs), sender)


def main(host, port):
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind((host, port))
    print(f"endpoint listening on udp://{host}:{sock.getsockname()[1]}", flush=True)
    inputs, last = (0.0, 0.0, 0.0), -1
    while True:
        packet, sender = sock.recvfrom(65536)
        if len(packet) < HEADER.size:
            continue  # malformed: ignore it
        magic, version, kind, sequence, time, step = HEADER.unpack_from(packet)
        if magic != MAGIC or version != VERSION:
            continue
        if kind == INIT:  # a new run: answer the outputs at the start time
            last = 0
            answer(sock, sender, sequence, time, law(*inputs))
        elif kind == INPUTS and sequence > last and len(packet) == HEADER.size + 8 * N_INPUTS:
            last = sequence  # older or repeated packets are ignored
            inputs = struct.unpack_from(f"<{N_INPUTS}d", packet, HEADER.size)
            answer(sock, sender, sequence, time + step, law(*inputs))  # the outputs after the step


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]))
