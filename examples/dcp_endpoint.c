/* A DCP slave in C (C99 and POSIX sockets, nothing else): examples/dcp_endpoint.py for a
 * controller that is not in Python, with the same slave description (dcp_endpoint.dcpx: inputs
 * x, y, psi with value references 1-3, outputs a_port, a_starboard with 4 and 5) and the same law.
 *
 *     cc -O2 -o dcp_endpoint examples/dcp_endpoint.c -lm
 *     ./dcp_endpoint HOST PORT        (PORT 0: a free one; the address is printed)
 *     seacosim hil medusa_fourier --remote Controller=dcp+udp://HOST:PORT \
 *         --dcpx Controller=examples/dcp_endpoint.dcpx
 *
 * DCP 1.0 over UDP, NRT (a step per STC_do_step) and SRT (a step per time resolution on its own
 * clock). A sketch of the state machine a master drives: every request from the master gets
 * RSP_ack and the states it leads to, in order, and a repeated request (the same sequence id:
 * the answer was lost) the same answer again; PDUs are little-endian, type id first. */
#define _POSIX_C_SOURCE 200809L
#include <arpa/inet.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/select.h>
#include <sys/socket.h>
#include <time.h>

enum { ALIVE, CONFIGURATION, PREPARING, PREPARED, CONFIGURING, CONFIGURED, INITIALIZING, INITIALIZED, SENDING_I,
       SYNCHRONIZING, SYNCHRONIZED, RUNNING, COMPUTING, COMPUTED, SENDING_D, STOPPING, STOPPED };
enum { NRT = 2, MAX_PORTS = 8 };
static const uint8_t UUID[16] = {0x5e, 0xac, 0x05, 0x10, 0xdc, 0xf2, 0x4e, 0x1a,
                                 0x9f, 0x5e, 0x0d, 0x1e, 0x0c, 0x0a, 0x1b, 0x2c}; /* as the .dcpx declares */

static int sock, state = ALIVE, mode = NRT, have_master = 0, n_inputs = 0, n_outputs = 0;
static struct sockaddr_in master, target;
static double inputs[3] = {70.26, 70.26, 5.14}; /* x, y, psi before the first inputs: the .dcpx's starts */
static uint64_t input_vr[MAX_PORTS], output_vr[MAX_PORTS];
static double period = 0.1, next_step = -1.0; /* next_step < 0: no clock running (NRT, or stopped) */
static uint16_t out_seq = 0;
/* the datagrams answering the last request, sent again unchanged if it comes again (its answer was lost) */
static int last_seq = -1, n_kept = 0;
static struct { uint8_t data[5 + 8 * MAX_PORTS]; size_t n; struct sockaddr_in to; } kept[8];

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

/* a_port, a_starboard in percent: the portside thruster alone also turns the vehicle (to port),
 * so it circles, slowly (20 %) while the origin lies from 60 degrees to starboard round to 120
 * degrees to port of the bow, where going ahead brings it closer, fast (60 %) elsewhere */
static void law(const double *in, double *out) {
    double bearing = atan2(-in[1], -in[0]) - in[2]; /* of the origin, from the bow, positive to port */
    out[0] = sin(bearing + 1.0471975511965976) > 0 ? 20.0 : 60.0; /* + 60 degrees */
    out[1] = 0.0;
}

static void send_to(const struct sockaddr_in *to, const uint8_t *pdu, size_t n) {
    sendto(sock, pdu, n, 0, (const struct sockaddr *)to, sizeof *to);
}

static void send_kept(const struct sockaddr_in *to, const uint8_t *pdu, size_t n) { /* part of an answer */
    send_to(to, pdu, n);
    if (n_kept < 8) {
        memcpy(kept[n_kept].data, pdu, n);
        kept[n_kept].n = n, kept[n_kept].to = *to, n_kept++;
    }
}

static void notify(int new_state) { /* NTF_state_changed: type, sender (slave id 1), state */
    uint8_t pdu[3] = {0xE0, 1, (uint8_t)new_state};
    state = new_state;
    send_kept(&master, pdu, sizeof pdu);
}

/* DAT_input_output: type, sequence id, data id 2, the values; `keep`: as part of a request's answer */
static void send_outputs(int keep) {
    uint8_t pdu[5 + 8 * MAX_PORTS];
    double values[2];
    uint16_t data_id = 2;
    law(inputs, values);
    pdu[0] = 0xF0;
    memcpy(pdu + 1, &out_seq, 2);
    memcpy(pdu + 3, &data_id, 2);
    for (int pos = 0; pos < n_outputs; pos++)
        memcpy(pdu + 5 + 8 * pos, &values[output_vr[pos] - 4], 8);
    (keep ? send_kept : send_to)(&target, pdu, 5 + 8 * (size_t)n_outputs);
    out_seq++;
}

static int same(const struct sockaddr_in *a, const struct sockaddr_in *b) {
    return a->sin_addr.s_addr == b->sin_addr.s_addr && a->sin_port == b->sin_port;
}

static void handle(const uint8_t *pdu, size_t n, const struct sockaddr_in *sender) {
    uint8_t kind = pdu[0];
    uint16_t seq, data_id, pos;
    if (kind == 0xF0 && n == 5 + 8 * (size_t)n_inputs) { /* the inputs, in CFG_input's order */
        for (pos = 0; pos < n_inputs; pos++)
            memcpy(&inputs[input_vr[pos] - 1], pdu + 5 + 8 * pos, 8);
        return;
    }
    if (kind < 0x01 || kind > 0x82 || n < 4 || (have_master && !same(sender, &master)))
        return; /* responses, unknown PDUs, other senders: dropped */
    memcpy(&seq, pdu + 1, 2);
    if (kind == 0x01) { /* STC_register: the description's uuid, then the op mode */
        if (n != 24 || memcmp(pdu + 5, UUID, 16) != 0)
            return;
        master = *sender, have_master = 1, mode = pdu[21];
    }
    if (seq == last_seq && kind != 0x01) { /* a repeat: its answer goes again, unchanged */
        for (int k = 0; k < n_kept; k++)
            send_to(&kept[k].to, kept[k].data, kept[k].n);
        return;
    }
    last_seq = seq, n_kept = 0;
    uint8_t ack[4] = {0xB0, 0, 0, 1}; /* RSP_ack: type, the request's sequence id, sender */
    memcpy(ack + 1, &seq, 2);
    send_kept(sender, ack, sizeof ack);
    switch (kind) {
    case 0x01: notify(CONFIGURATION); break;
    case 0x20: { /* CFG_time_res: numerator, denominator */
        uint32_t num, den;
        memcpy(&num, pdu + 4, 4), memcpy(&den, pdu + 8, 4);
        period = (double)num / den;
        break;
    }
    case 0x22: case 0x23: { /* CFG_input / CFG_output: data id, position, value reference */
        uint64_t vr;
        memcpy(&data_id, pdu + 4, 2), memcpy(&pos, pdu + 6, 2), memcpy(&vr, pdu + 8, 8);
        if (pos < MAX_PORTS && kind == 0x22 && vr >= 1 && vr <= 3)
            input_vr[pos] = vr, n_inputs = pos + 1 > n_inputs ? pos + 1 : n_inputs;
        if (pos < MAX_PORTS && kind == 0x23 && vr >= 4 && vr <= 5)
            output_vr[pos] = vr, n_outputs = pos + 1 > n_outputs ? pos + 1 : n_outputs;
        break;
    }
    case 0x25: { /* CFG_target_network_information: where the outputs go (address 0: the master's) */
        uint16_t port;
        uint32_t ip;
        memcpy(&port, pdu + 7, 2), memcpy(&ip, pdu + 9, 4);
        target = *sender;
        target.sin_port = htons(port);
        if (ip)
            target.sin_addr.s_addr = htonl(ip);
        break;
    }
    case 0x03: notify(PREPARING), notify(PREPARED); break;
    case 0x04: notify(CONFIGURING), notify(CONFIGURED); break;
    case 0x05: notify(INITIALIZING), notify(INITIALIZED); break;
    case 0x08: { /* STC_send_outputs */
        int initial = state == INITIALIZED;
        notify(initial ? SENDING_I : SENDING_D);
        send_outputs(1);
        notify(initial ? CONFIGURED : RUNNING);
        break;
    }
    case 0x06: { /* STC_run: its start time in Unix seconds (SRT) */
        int64_t start;
        memcpy(&start, pdu + 5, 8);
        if (mode != NRT) {
            double ahead = (double)start - (double)time(NULL);
            next_step = now() + (ahead > 0 ? ahead : 0);
        }
        if (state == CONFIGURED)
            notify(SYNCHRONIZING), notify(SYNCHRONIZED);
        else
            notify(RUNNING);
        break;
    }
    case 0x07: notify(COMPUTING), notify(COMPUTED); break; /* STC_do_step: the law is memoryless */
    case 0x09: next_step = -1.0, notify(STOPPING), notify(STOPPED); break;
    case 0x02: notify(ALIVE), have_master = 0; break; /* STC_deregister */
    }
}

int main(int argc, char **argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: %s HOST PORT\n", argv[0]);
        return 2;
    }
    struct sockaddr_in own = {.sin_family = AF_INET, .sin_port = htons((uint16_t)atoi(argv[2]))};
    socklen_t length = sizeof own;
    sock = socket(AF_INET, SOCK_DGRAM, 0);
    if (inet_pton(AF_INET, argv[1], &own.sin_addr) != 1 || bind(sock, (struct sockaddr *)&own, sizeof own) != 0) {
        perror("endpoint: cannot listen there");
        return 1;
    }
    getsockname(sock, (struct sockaddr *)&own, &length);
    printf("endpoint listening on dcp+udp://%s:%d\n", argv[1], ntohs(own.sin_port));
    fflush(stdout);
    for (;;) {
        fd_set readable;
        FD_ZERO(&readable);
        FD_SET(sock, &readable);
        double wait = next_step < 0 ? -1.0 : next_step - now();
        struct timeval timeout = {0, 0};
        if (wait > 0)
            timeout.tv_sec = (time_t)wait, timeout.tv_usec = (suseconds_t)((wait - (time_t)wait) * 1e6);
        if (select(sock + 1, &readable, NULL, NULL, wait < 0 ? NULL : &timeout) > 0) {
            uint8_t pdu[65536];
            struct sockaddr_in sender;
            socklen_t size = sizeof sender;
            ssize_t n = recvfrom(sock, pdu, sizeof pdu, 0, (struct sockaddr *)&sender, &size);
            if (n > 0)
                handle(pdu, (size_t)n, &sender);
        }
        while (next_step >= 0 && now() >= next_step) { /* SRT: the outputs once a period, on the clock */
            next_step += period;
            if (state == RUNNING)
                send_outputs(0);
        }
    }
}
