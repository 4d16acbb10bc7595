"""HIL-style runs on loopback: a controller served as a DCP slave in another process, paced to
the wall clock, equal to the in-process Jacobi run in NRT and SRT; request drops held for
exactly one step each; a dead slave met by the fail-safe, a restarted one resynchronised;
third-party PDUs counted and ignored; bad addresses refused before the run."""

import json
import re
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

from seacosim.cli import main
from seacosim.orchestration.hil import run_hil
from seacosim.orchestration.homing.results import homing_metrics, run_homing_system
from seacosim.orchestration.algorithms import JACOBI
from seacosim.orchestration.master import run
from seacosim.orchestration.shipped import SYSTEMS
from seacosim.orchestration.system import SystemFileError, load_system

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


class Served:
    """`seacosim serve` (or another endpoint command) in its own process, on a free loopback port."""

    def __init__(self, command):
        self.process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        line = self.process.stdout.readline()
        assert " on dcp+udp://" in line, line + self.process.stdout.read()
        self.address = line.strip().rsplit(" ", 1)[-1]

    def kill(self):
        self.process.kill()
        self.process.wait(timeout=10)


@pytest.fixture
def controller(fmu_dir):
    served = Served([sys.executable, "-m", "seacosim.cli", "serve", "medusa_fourier.Controller", "--fmus", str(fmu_dir),
                     "--listen", "dcp+udp://127.0.0.1:0"])
    yield served
    served.kill()


def as_jacobi(columns, rows, fmu_dir, stop_time):
    """(the HIL rows in the in-process Jacobi run's columns, that run's rows)."""
    their_columns, theirs = run(load_system(SYSTEMS["medusa_fourier"], fmu_dir), algorithm=JACOBI, stop_time=stop_time)
    return np.array(rows)[:, [columns.index(c) for c in their_columns]], np.array(theirs)


def read_csv(path):
    import csv

    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def foreign_pdus():
    """What a third party on the same host may send a served slave: every control PDU (with the
    master's receiver id, 1, and sequence ids around the master's), data of a high sequence id,
    responses, and datagrams that are no PDU at all (empty, an unknown type id, truncated)."""
    from seacosim.orchestration import dcp
    from seacosim.orchestration.dcp import PduType as T, State as S

    def stc(type_id, seq, **fields):
        return dcp.encode(dcp.pdu(type_id, pdu_seq_id=seq, receiver=1, **fields))

    valid = [stc(T.STC_register, 0, state_id=S.ALIVE, slave_uuid=bytes(16), op_mode=dcp.OpMode.NRT, major_version=1,
                 minor_version=0),
             stc(T.STC_deregister, 20, state_id=S.RUNNING), stc(T.STC_stop, 21, state_id=S.RUNNING),
             stc(T.STC_reset, 22, state_id=S.STOPPED), stc(T.CFG_clear, 23), stc(T.INF_state, 24),
             stc(T.STC_do_step, 25, state_id=S.RUNNING, steps=7),
             dcp.encode(dcp.pdu(T.DAT_input_output, dcp.float64s([1.0, 2.0, 3.0]), pdu_seq_id=60000, data_id=1)),
             dcp.encode(dcp.pdu(T.RSP_ack, resp_seq_id=3, sender=1))]
    malformed = [b"", b"\x55", b"\x06\x01\x00", b"\xff" * 64, stc(T.STC_run, 26, state_id=S.RUNNING, start_time=0)[:-1]]
    return valid, malformed


def test_pdus_from_another_sender_cannot_steer_a_session(controller, fmu_dir):
    """A third party floods the served controller with control, data and malformed PDUs while a
    run is on: the run equals the clean Jacobi run, every foreign PDU is counted, and the slave
    exits on SIGINT with its counts."""
    import signal
    import socket
    import time

    host, port = controller.address.removeprefix("dcp+udp://").rsplit(":", 1)
    valid, malformed = foreign_pdus()
    packets = valid + malformed
    sent = []

    def attack():
        time.sleep(0.5)  # the master's STC_register first: once a session is on, nothing from elsewhere counts
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as attacker:
            while not done.is_set():
                packet = packets[len(sent) % len(packets)]
                attacker.sendto(packet, (host, int(port)))
                sent.append(packet)
                time.sleep(0.002)

    done = threading.Event()
    thread = threading.Thread(target=attack)
    thread.start()
    try:
        columns, rows, report = run_hil("medusa_fourier", remotes=[f"Controller={controller.address}"], factor=20.0,
                                        stop_time=100.0, fmu_dir=fmu_dir, deadline=0.5)
    finally:
        done.set()
        thread.join()
    ours, theirs = as_jacobi(columns, rows, fmu_dir, 100.0)
    assert np.max(np.abs(ours - theirs) / np.maximum(1.0, np.abs(theirs))) <= 1e-12
    assert report["links"]["Controller"]["received"] == 1001
    time.sleep(0.3)  # the last foreign PDUs handled
    controller.process.send_signal(signal.SIGINT)
    out, _ = controller.process.communicate(timeout=10)
    assert controller.process.returncode == 0
    summary = out.strip().splitlines()[-1]
    counts = {name: int(re.search(rf"{name} (\d+)", summary).group(1))
              for name in ("malformed", "foreign", "received", "refused", "queries while idle")}
    assert len(sent) > 500 and "1 sessions" in summary  # the flood's own STC_register never started one
    # before the master's STC_register and after its STC_deregister the flood's PDUs meet no session: an
    # STC_register with a wrong uuid is refused, INF_state answered as a query, the rest foreign or malformed
    assert counts["foreign"] + counts["malformed"] + counts["refused"] + counts["queries while idle"] >= len(sent)
    assert counts["malformed"] >= len(malformed) * (len(sent) // len(packets))
    assert "not the session of" in out
    assert counts["received"] >= len(sent) + 1001


def test_link_columns_and_the_misses_file_count_what_the_link_did(controller, fmu_dir, tmp_path):
    faults = scenario(tmp_path, "version: 1\nseed: 11\nlinks:\n  Controller: {drop: 0.1, deadline: 0.01}\n")
    output = tmp_path / "run.csv"
    columns, rows, report = run_hil("medusa_fourier", remotes=[f"Controller={controller.address}"], factor=200.0,
                                    scenario=faults, stop_time=100.0, fmu_dir=fmu_dir, output=output)
    link = report["links"]["Controller"]
    written = read_csv(output)
    assert len(written) == 1001 and 50 < link["dropped"] < 150  # 10 % of 1000 requests
    total = {c: sum(float(row[f"Controller.link.{c}"]) for row in written) for c in
             ("received", "dropped", "late", "held", "failsafe")}
    assert total["dropped"] == link["dropped"] and total["received"] == link["received"]  # INIT's answer included
    assert total["held"] == link["held_steps"] and total["failsafe"] == link["failsafe_steps"]
    assert total["late"] <= link["late"]  # a late answer to the last request comes after the last row, if at all
    misses = read_csv(output.with_suffix(".misses.csv"))
    assert len(misses) == link["misses"] == link["held_steps"] + link["failsafe_steps"]
    assert sum(m["cause"] == "dropped" for m in misses) == link["dropped"]
    assert all(m["component"] == "Controller" and m["step"] == m["sequence"] and m["wall_clock"] for m in misses)
    assert [float(m["time"]) for m in misses] == sorted(float(m["time"]) for m in misses)


def test_hil_reports_the_homing_metrics_and_plots_as_run_does(controller, fmu_dir, tmp_path, capsys):
    png = tmp_path / "hil.png"
    assert main(["hil", "medusa_fourier", "--remote", f"Controller={controller.address}", "--real-time-factor", "50",
                 "--stop-time", "100", "--fmus", str(fmu_dir), "--deadline", "0.5", "--plot", str(png), "--json"]) == 0
    report = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    jacobi = run_homing_system("medusa_fourier", algorithm=JACOBI, stop_time=100.0, fmu_dir=fmu_dir)
    assert set(report["metrics"]) == set(jacobi)
    assert report["metrics"]["J_ISE"] == pytest.approx(jacobi["J_ISE"], rel=1e-12)
    assert report["metrics"]["J_E"] == pytest.approx(jacobi["J_E"], rel=1e-12)
    assert png.is_file() and png.stat().st_size > 10_000
    assert main(["hil", "medusa_fourier", "--remote", f"Controller={controller.address}", "--real-time-factor", "50",
                 "--stop-time", "20", "--fmus", str(fmu_dir), "--deadline", "0.5"]) == 0
    printed = capsys.readouterr().out
    assert "J_ISE" in printed and "t_first" in printed and "link Controller" in printed


def test_what_the_os_granted_for_real_time_is_in_the_report(controller, fmu_dir):
    """--rt-priority, --cpus and --lock-memory: each in the report's os_real_time, granted or
    refused with a reason; the run's results are those of a run without them. In a child
    process, so that this one keeps its scheduling."""
    done = subprocess.run([sys.executable, "-m", "seacosim.cli", "hil", "medusa_fourier", "--remote",
                           f"Controller={controller.address}", "--real-time-factor", "50", "--stop-time", "20",
                           "--fmus", str(fmu_dir), "--deadline", "0.5", "--rt-priority", "5", "--cpus", "0",
                           "--lock-memory", "--json"], capture_output=True, text=True, check=True)
    report = json.loads(done.stdout.strip().splitlines()[-1])
    granted = report["os_real_time"]
    assert [granted[k]["requested"] for k in ("scheduler", "affinity", "memory_locked")] == [
        "SCHED_FIFO priority 5", "CPUs [0]", "mlockall(MCL_CURRENT | MCL_FUTURE)"]
    assert all(entry["granted"] or entry["reason"] for entry in granted.values())
    jacobi = run_homing_system("medusa_fourier", algorithm=JACOBI, stop_time=20.0, fmu_dir=fmu_dir)
    assert report["metrics"]["J_ISE"] == pytest.approx(jacobi["J_ISE"], rel=1e-12)


def test_events_on_a_remote_controllers_inputs_apply_as_they_do_in_process(controller, fmu_dir, tmp_path, capsys):
    """Bias, noise, override and release on the served controller's inputs, as the README's example
    has them: the HIL run equals `run`'s Jacobi run of the same scenario; its links under `run`
    are a warning."""
    from seacosim.orchestration.cosim import run_system

    events = scenario(tmp_path, "version: 1\nseed: 7\nevents:\n"
                                "  - {time: 30, set: Plant.current_y, value: -0.03}\n"
                                "  - {time: 40, bias: Controller.x, value: 2.0}\n"
                                "  - {time: 40, noise: Controller.y, value: 0.5}\n"
                                "  - {time: 20, override: Controller.psi, value: 0.5}\n"
                                "  - {time: 80, release: Controller.x}\n"
                                "  - {time: 90, release: Controller.psi}\n"
                                "links:\n  Controller: {deadline: 0.5}\n")
    columns, rows, report = run_hil("medusa_fourier", remotes=[f"Controller={controller.address}"], factor=50.0,
                                    scenario=events, stop_time=120.0, fmu_dir=fmu_dir)
    assert len(report["events"]) == 6 and report["links"]["Controller"]["held_steps"] == 0
    capsys.readouterr()
    clean = run_system("medusa_fourier", algorithm=JACOBI, stop_time=120.0, fmu_dir=fmu_dir, scenario=events)
    assert "links: Controller is not remote in this run" in capsys.readouterr().err
    ours = np.array(rows)[:, [columns.index(c) for c in clean.columns]]
    theirs = np.array(clean.rows)
    assert ours.shape == theirs.shape == (1201, len(clean.columns))
    assert np.max(np.abs(ours - theirs) / np.maximum(1.0, np.abs(theirs))) <= 1e-12
    parameter = scenario(tmp_path, "version: 1\nevents:\n  - {time: 10, set: Controller.failed_thruster, value: 2}\n")
    with pytest.raises(SystemFileError, match="Controller is remote; events apply to its inputs"):
        run_hil("medusa_fourier", remotes=[f"Controller={controller.address}"], scenario=parameter, stop_time=20.0,
                fmu_dir=fmu_dir)


def test_max_lost_ends_the_run_naming_the_link_and_the_count(controller, fmu_dir, tmp_path, capsys):
    faults = scenario(tmp_path, "version: 1\nseed: 11\nlinks:\n  Controller: {drop: 0.1, deadline: 0.01}\n")
    output = tmp_path / "run.csv"
    code = main(["hil", "medusa_fourier", "--remote", f"Controller={controller.address}", "--real-time-factor", "200",
                 "--scenario", faults, "--stop-time", "1000", "--fmus", str(fmu_dir), "--output", str(output),
                 "--max-lost", "5"])
    error = capsys.readouterr().err
    assert code != 0
    assert "link Controller (dcp+udp://" in error and "6 requests lost" in error and "more than --max-lost 5" in error
    misses = read_csv(output.with_suffix(".misses.csv"))
    written = read_csv(output)  # the rows up to the failure
    assert len(misses) == 6 and 0 < len(written) < 10001
    assert sum(float(row["Controller.link.dropped"]) for row in written) == \
        sum(m["cause"] == "dropped" for m in misses[:-1])  # the failing step has no row
    assert float(misses[-1]["time"]) == pytest.approx(float(written[-1]["time"]) + 0.1)


def scenario(tmp_path, text):
    path = tmp_path / "scenario.yaml"
    path.write_text(text)
    return str(path)


@pytest.mark.slow
def test_served_controller_at_50_times_real_time_equals_the_jacobi_run(controller, fmu_dir, tmp_path):
    # a generous deadline: on a loaded machine a late answer then delays the step instead of being held
    columns, rows, report = run_hil("medusa_fourier", remotes=[f"Controller={controller.address}"], factor=50.0,
                                    stop_time=200.0, fmu_dir=fmu_dir, deadline=0.5)
    ours, theirs = as_jacobi(columns, rows, fmu_dir, 200.0)
    assert ours.shape == theirs.shape == (2001, len(columns) - 5)  # the link's five status columns apart
    assert np.max(np.abs(ours - theirs) / np.maximum(1.0, np.abs(theirs))) <= 1e-12
    link = report["links"]["Controller"]
    assert (link["held_steps"], link["failsafe_steps"], link["lost"], link["malformed"]) == (0, 0, 0, 0)
    assert link["sent"] == link["received"] == 2001  # the factor reached is bench_hil's figure, not a test's
    assert report["op_mode"] == "NRT"


@pytest.mark.slow
def test_served_controller_in_soft_real_time_equals_the_jacobi_run(controller, fmu_dir):
    """SRT at K = 1: the slave steps on its own clock, the master half a period ahead of it; over
    20 s (the command leaves its bound at 6.5 s) every row equals the Jacobi run. Its margin is
    half a period (50 ms) each way, so only a stall that long could make it differ."""
    columns, rows, report = run_hil("medusa_fourier", remotes=[f"Controller={controller.address}"], stop_time=20.0,
                                    fmu_dir=fmu_dir)
    assert report["op_mode"] == "SRT" and report["links"]["Controller"]["received"] == 201
    ours, theirs = as_jacobi(columns, rows, fmu_dir, 20.0)
    command = [c for c in columns if not c.startswith("Controller.link.")].index("Controller.a_port")
    assert np.ptp(theirs[:, command]) > 10.0  # a command one step late would show
    assert np.max(np.abs(ours - theirs) / np.maximum(1.0, np.abs(theirs))) <= 1e-12


def test_served_fmi3_controller_stands_in_for_the_fmi2_one(fmu_dir, tmp_path):
    """An FMI 3.0 FourierHoming served as the remote controller of the FMI 2.0 system, the master
    told of it by the slave description `serve --describe` writes: the same run."""
    described = tmp_path / "controller.dcpx"
    target = ["medusa_fourier_fmi3.Controller", "--fmus", str(fmu_dir)]
    assert main(["serve", *target, "--listen", "dcp+udp://127.0.0.1:0", "--describe", str(described)]) == 0
    served = Served([sys.executable, "-m", "seacosim.cli", "serve", *target, "--listen", "dcp+udp://127.0.0.1:0"])
    try:
        columns, rows, report = run_hil("medusa_fourier", remotes=[f"Controller={served.address}"], factor=50.0,
                                        stop_time=100.0, fmu_dir=fmu_dir, deadline=0.5,
                                        descriptions=[f"Controller={described}"])
    finally:
        served.kill()
    ours, theirs = as_jacobi(columns, rows, fmu_dir, 100.0)
    assert ours.shape == theirs.shape == (1001, len(columns) - 5)
    assert np.max(np.abs(ours - theirs) / np.maximum(1.0, np.abs(theirs))) <= 1e-12
    assert report["links"]["Controller"]["received"] == 1001


@pytest.mark.slow
def test_ten_percent_drop_is_held_step_for_step_and_the_vehicle_still_homes(controller, fmu_dir, tmp_path):
    # each drop waits out the deadline: 10 ms, twice the shortest the harness allows
    faults = scenario(tmp_path, "version: 1\nseed: 11\nlinks:\n  Controller: {drop: 0.1, deadline: 0.01}\n")
    columns, rows, report = run_hil("medusa_fourier", remotes=[f"Controller={controller.address}"], factor=200.0,
                                    scenario=faults, stop_time=1300.0, fmu_dir=fmu_dir)
    link = report["links"]["Controller"]
    assert len(rows) == 13001
    assert 1100 < link["dropped"] < 1500  # 10 % of 13000
    # every drop is one held step; a loaded machine may add a few held steps of late answers, counted apart
    assert link["held_for_drops"] == link["dropped"] and link["failsafe_steps"] == 0
    assert link["held_steps"] - link["held_for_drops"] <= link["late"] + 5
    print(f"\n{link['dropped']} packets dropped, {link['held_steps']} steps held ({link['held_for_drops']} for drops)")
    system = load_system(SYSTEMS["medusa_fourier"], fmu_dir)
    dropped = homing_metrics(columns, rows, system)
    clean = homing_metrics(*run(system, algorithm=JACOBI, stop_time=1300.0), system)
    print(f"\ntimes to reach R_f = 5 m, first entry / entry to stay: with 10 % drop {dropped['t_first']} / "
          f"{dropped['t_stay']} s, without {clean['t_first']} / {clean['t_stay']} s")
    assert dropped["t_first"] is not None and dropped["t_stay"] is not None


def test_outage_delay_and_duplicates_on_the_link(controller, fmu_dir, tmp_path):
    faults = scenario(tmp_path, "version: 1\nseed: 5\nlinks:\n  Controller: {delay: 0.002, jitter: 0.001, "
                                "duplicate: 0.3, outage: [20, 25], hold: 1.0, failsafe: {a_port: 7.5}}\n")
    columns, rows, report = run_hil("medusa_fourier", remotes=[f"Controller={controller.address}"], factor=100.0,
                                    scenario=faults, stop_time=40.0, fmu_dir=fmu_dir, deadline=0.05)
    link = report["links"]["Controller"]
    around = [t for t in link["transitions"] if 19.9 < t["time"] < 29.0]  # a loaded machine may add late answers
    assert [t["state"] for t in around] == ["hold", "failsafe", "recovered"]
    hold, failsafe, recovered = (t["time"] for t in around)
    assert hold == pytest.approx(20.1) and failsafe == pytest.approx(21.0)  # the answer of 20.1 s is the first lost
    # fail-safe does not wait, so the first answers after the outage (delayed 2 +- 1 ms: 2 to 3 steps at
    # K = 100) arrive between steps; it is back within three seconds of simulation time (30 ms of wall
    # time: a CI run on this loaded 2-core machine measured 27.2 s)
    assert 25.1 < recovered < 28.5
    assert link["dropped"] == 51  # the requests sent at 20 .. 25 s
    assert link["failsafe_steps"] >= round((recovered - 21.0) / 0.1)
    assert link["duplicated"] > 100 and link["malformed"] == 0
    data = np.array(rows)
    during = (data[:, 0] >= failsafe - 1e-9) & (data[:, 0] < recovered - 1e-9)
    assert np.all(data[during, columns.index("Controller.a_port")] == 7.5)  # the scenario's fail-safe value


def test_killed_controller_meets_the_fail_safe_and_the_plant_runs_on(controller, fmu_dir, tmp_path):
    output = tmp_path / "run.csv"
    threading.Timer(1.0, controller.kill).start()  # at about t = 50 s of the 100 s run
    columns, rows, report = run_hil("medusa_fourier", remotes=[f"Controller={controller.address}"], factor=50.0,
                                    stop_time=100.0, fmu_dir=fmu_dir, output=output, deadline=0.05)
    transitions = report["links"]["Controller"]["transitions"]
    assert [t["state"] for t in transitions] == ["hold", "failsafe"]
    hold, failsafe = (t["time"] for t in transitions)
    assert 20.0 < hold < 90.0 and failsafe - hold == pytest.approx(1.0, abs=0.15)  # within the 1 s hold time
    data = np.array(rows)
    after = data[:, 0] >= failsafe - 1e-9
    assert np.all(data[after, columns.index("Controller.a_port")] == 0.0)  # no thrust: the fail-safe
    assert np.all(np.diff(data[after, columns.index("Plant.u")]) < 0.0)  # the plant runs on, slowing down
    assert len(output.read_text().splitlines()) == 1 + 1001  # the CSV is complete


def test_a_restarted_slave_is_configured_and_started_again_before_its_outputs_count(fmu_dir, tmp_path):
    """The served controller killed at about t = 50 s and started again on the same port a
    second later: the master in fail-safe finds it ALIVE, takes it through the state machine
    again (logged), and its commands count from then on."""
    command = [sys.executable, "-m", "seacosim.cli", "serve", "medusa_fourier.Controller", "--fmus", str(fmu_dir)]
    first = Served([*command, "--listen", "dcp+udp://127.0.0.1:0"])
    port = first.address.rsplit(":", 1)[1]
    again = []
    threading.Timer(1.0, first.kill).start()
    threading.Timer(2.0, lambda: again.append(Served([*command, "--listen", f"dcp+udp://127.0.0.1:{port}"]))).start()
    try:
        columns, rows, report = run_hil("medusa_fourier", remotes=[f"Controller={first.address}"], factor=50.0,
                                        stop_time=250.0, fmu_dir=fmu_dir, deadline=0.05)
    finally:
        for served in again:
            served.kill()
    link = report["links"]["Controller"]
    assert [t["state"] for t in link["transitions"]] == ["hold", "failsafe", "resynchronised", "recovered"]
    hold, failsafe, resynchronised, recovered = (t["time"] for t in link["transitions"])
    assert resynchronised == recovered and link["resyncs"] == 1
    data = np.array(rows)
    after = data[:, 0] > recovered + 1.0
    assert np.all(data[after, columns.index("Controller.link.received")] == 1)
    assert np.all(data[after, columns.index("Controller.a_port")] != 0.0)  # commands again, not the fail-safe


def test_ipv6_slave_and_master_equal_the_jacobi_run(fmu_dir):
    served = Served([sys.executable, "-m", "seacosim.cli", "serve", "medusa_fourier.Controller", "--fmus", str(fmu_dir),
                     "--listen", "dcp+udp://[::1]:0"])
    try:
        assert served.address.startswith("dcp+udp://[::1]:")
        columns, rows, report = run_hil("medusa_fourier", remotes=[f"Controller={served.address}"], factor=50.0,
                                        stop_time=50.0, fmu_dir=fmu_dir, deadline=0.5)
    finally:
        served.kill()
    ours, theirs = as_jacobi(columns, rows, fmu_dir, 50.0)
    assert np.max(np.abs(ours - theirs) / np.maximum(1.0, np.abs(theirs))) <= 1e-12
    assert report["links"]["Controller"]["received"] == 501


def test_step_size_of_the_hil_run_is_the_slaves_step(controller, fmu_dir):
    columns, rows, report = run_hil("medusa_fourier", remotes=[f"Controller={controller.address}"], factor=50.0,
                                    stop_time=20.0, step_size=0.2, fmu_dir=fmu_dir, deadline=0.5)
    their_columns, theirs = run(load_system(SYSTEMS["medusa_fourier"], fmu_dir), algorithm=JACOBI, stop_time=20.0,
                                step_size=0.2)
    ours = np.array(rows)[:, [columns.index(c) for c in their_columns]]
    assert ours.shape == (101, len(their_columns)) and report["steps"] == 101
    assert np.max(np.abs(ours - theirs) / np.maximum(1.0, np.abs(theirs))) <= 1e-12


def test_hard_real_time_ends_the_run_at_the_first_step_without_its_answer(controller, fmu_dir, tmp_path, capsys):
    output = tmp_path / "run.csv"
    threading.Timer(3.5, controller.kill).start()  # the run starts 1.5 to 2.5 s after the call
    code = main(["hil", "medusa_fourier", "--remote", f"Controller={controller.address}", "--hard-real-time",
                 "--stop-time", "20", "--fmus", str(fmu_dir), "--output", str(output)])
    error = capsys.readouterr().err
    assert code == 3
    assert "link Controller (dcp+udp://" in error and "within its 100 ms deadline (--hard-real-time)" in error
    written = read_csv(output)  # the rows up to the miss
    assert 0 < len(written) < 201 and all(row["Controller.link.received"] == "1" for row in written)


@pytest.mark.parametrize("mode, factor, stop", [("nrt", 100.0, 300.0), ("srt", 1.0, 5.0)])
def test_reference_endpoint_in_plain_python_runs_as_the_controller(fmu_dir, mode, factor, stop):
    """examples/dcp_endpoint.py, a DCP slave in plain standard-library Python, with its .dcpx:
    in NRT, and in SRT on its own clock, its command of t_i is its law of the plant outputs of
    t_(i-1), one step late as in Jacobi."""
    client = Served([sys.executable, str(EXAMPLES / "dcp_endpoint.py"), "127.0.0.1", "0"])
    try:
        columns, rows, report = run_hil("medusa_fourier", remotes=[f"Controller={client.address}"], factor=factor,
                                        stop_time=stop, fmu_dir=fmu_dir, deadline=0.5 if mode == "nrt" else None,
                                        mode=mode, descriptions=[f"Controller={EXAMPLES / 'dcp_endpoint.dcpx'}"])
    finally:
        client.kill()
    link = report["links"]["Controller"]
    assert report["op_mode"] == mode.upper()
    n = round(stop / 0.1) + 1
    if mode == "nrt":  # lockstep: every answer, whatever the load
        assert link["received"] == n and link["held_steps"] == 0
    sys.path.insert(0, str(EXAMPLES))
    from dcp_endpoint import law

    data = np.array(rows)
    fresh = data[1:, columns.index("Controller.link.received")] == 1
    x, y, psi, a = (data[:, columns.index(name)] for name in ("Plant.x", "Plant.y", "Plant.psi", "Controller.a_port"))
    expected = np.array([law(*s)[0] for s in zip(x[:-1], y[:-1], psi[:-1])])
    # SRT on a loaded machine may hold a step: each fresh command is still the law of the step before
    assert np.array_equal(a[1:][fresh], expected[fresh]) and fresh.sum() > 0.9 * (n - 1)


def test_reference_endpoint_homes_the_vehicle_from_the_systems_start_values(fmu_dir, monkeypatch):
    """The example endpoint (in a thread here, so that its law's arguments can be recorded)
    answers the start with the law of the plant's x0, y0, psi0, which its .dcpx declares and
    the master sends as the initial inputs, and brings the vehicle within R_f = 5 m of the
    origin in the system's stop time, with only the portside thruster."""
    import socket

    monkeypatch.syspath_prepend(str(EXAMPLES))
    import dcp_endpoint

    used, law = [], dcp_endpoint.law
    monkeypatch.setattr(dcp_endpoint, "law", lambda *inputs: used.append(inputs) or law(*inputs))
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    slave = dcp_endpoint.Slave(sock)

    def serve():  # NRT: every answer is a request's; the socket's closing ends it
        while True:
            try:
                slave.handle(*sock.recvfrom(65536))
            except OSError:
                return

    threading.Thread(target=serve, daemon=True).start()
    system = load_system(SYSTEMS["medusa_fourier"], fmu_dir)
    try:
        columns, rows, report = run_hil(
            "medusa_fourier", remotes=[f"Controller=dcp+udp://127.0.0.1:{sock.getsockname()[1]}"], factor=1e4,
            mode="nrt", deadline=0.5, fmu_dir=fmu_dir, descriptions=[f"Controller={EXAMPLES / 'dcp_endpoint.dcpx'}"])
    finally:
        sock.close()
    start = tuple(system.components["Plant"].parameters[name] for name in ("x0", "y0", "psi0"))
    assert used[0] == start == tuple(dcp_endpoint.START)
    assert report["links"]["Controller"]["received"] == len(rows) == round(system.stop_time / 0.1) + 1
    data = np.array(rows)
    distance = np.hypot(data[:, columns.index("Plant.x")], data[:, columns.index("Plant.y")])
    assert distance[0] > 90.0 and distance[-1] <= 5.0
    assert np.all(data[:, columns.index("Plant.a_starboard_applied")] == 0.0)


def test_reference_endpoint_answers_a_repeated_request_with_the_same_datagrams(monkeypatch):
    """A request the master sends again (its answer came too late) gets the answer it got,
    unchanged: answered afresh, its outputs would carry the next sequence id and the master,
    which takes only the output it asked for, would stay one answer behind (every later
    answer refused: a loaded machine's run stayed in fail-safe from its first late step)."""
    import socket

    from seacosim.orchestration import dcp
    from seacosim.orchestration.dcp import PduType as T, State as S

    monkeypatch.syspath_prepend(str(EXAMPLES))
    import dcp_endpoint

    master, slave_sock = (socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(2))
    for s in (master, slave_sock):
        s.bind(("127.0.0.1", 0))
        s.settimeout(1.0)
    slave, here = dcp_endpoint.Slave(slave_sock), master.getsockname()

    def request(type_id, seq, **fields):  # the datagrams of the answer, in order
        slave.handle(dcp.encode(dcp.pdu(type_id, pdu_seq_id=seq, receiver=1, **fields)), here)
        master.settimeout(0.05)
        answer = []
        while True:
            try:
                answer.append(master.recv(65536))
            except TimeoutError:
                return answer

    request(T.STC_register, 1, state_id=S.ALIVE, slave_uuid=dcp_endpoint.UUID, op_mode=dcp.OpMode.NRT,
            major_version=1, minor_version=0)
    request(T.CFG_output, 2, data_id=2, pos=0, source_vr=4)
    request(T.CFG_target_network_information, 3, data_id=2, transport_protocol=0, port=here[1], ip_address=0)
    first = request(T.STC_send_outputs, 4, state_id=S.COMPUTED)
    again = request(T.STC_send_outputs, 4, state_id=S.COMPUTED)
    outputs = [dcp.decode(d) for d in first if dcp.decode(d).type == T.DAT_input_output]
    assert len(outputs) == 1 and again == first  # the same datagrams, the output's sequence id too
    after = [dcp.decode(d) for d in request(T.STC_send_outputs, 5, state_id=S.COMPUTED)]
    assert [p.pdu_seq_id for p in after if p.type == T.DAT_input_output] == [outputs[0].pdu_seq_id + 1]


def test_a_slave_that_answers_a_repeat_afresh_costs_the_master_one_step_not_the_run(fmu_dir, monkeypatch):
    """A slave that answers a repeated STC_send_outputs with new outputs (the next sequence id:
    DCP slaves written by hand do) once its first answer came too late: the master refuses the
    output it did not ask for as this step's answer, but takes its sequence id as the slave's
    newest, so the next request is answered in lockstep again (it stayed one behind, every
    later answer refused: 7 of 16001 answers on a loaded machine)."""
    import socket
    import time

    monkeypatch.syspath_prepend(str(EXAMPLES))
    import dcp_endpoint

    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    slave, steps = dcp_endpoint.Slave(sock), []

    def serve():
        while True:
            try:
                pdu, sender = sock.recvfrom(65536)
            except OSError:
                return
            slave.last_seq = None  # every repeat answered afresh
            if pdu[0] == 0x08 and len(steps) == 50:  # the 50th STC_send_outputs: answered late
                time.sleep(0.3)
            steps.append(pdu[0]) if pdu[0] == 0x08 else None
            slave.handle(pdu, sender)

    threading.Thread(target=serve, daemon=True).start()
    try:
        columns, rows, report = run_hil(
            "medusa_fourier", remotes=[f"Controller=dcp+udp://127.0.0.1:{sock.getsockname()[1]}"], factor=100.0,
            stop_time=30.0, mode="nrt", deadline=0.1, fmu_dir=fmu_dir,
            descriptions=[f"Controller={EXAMPLES / 'dcp_endpoint.dcpx'}"])
    finally:
        sock.close()
    link = report["links"]["Controller"]
    assert link["held_steps"] > 0 and link["received"] >= len(rows) - 30  # a few steps held, not the run
    received = [row[columns.index("Controller.link.received")] for row in rows]
    assert all(received[-100:])  # in lockstep again to the end


@pytest.mark.parametrize("argv, message", [
    (["--remote", "Controller=tcp://127.0.0.1:1"], "--remote Controller=tcp://127.0.0.1:1: address"),
    (["--remote", "Controller=dcp+udp://127.0.0.1:99999"], "is not dcp+udp://HOST:PORT"),
    (["--remote", "Controller=dcp+udp://::1:4000"], "an IPv6 host in brackets"),
    (["--remote", "Pilot=dcp+udp://127.0.0.1:4000"], "system medusa_fourier has no component 'Pilot'"),
    (["--remote", "Controller"], "expected COMPONENT=dcp+udp://HOST:PORT"),
    (["--remote", "Controller=dcp+udp://127.0.0.1:4000", "--set", "Controller.lambda=0.5"], "Controller is remote"),
    (["--real-time-factor", "0"], "--real-time-factor must lie in [0.001, 1e+06]"),
    (["--real-time-factor", "1e-300"], "--real-time-factor must lie in"),
    (["--remote", "Controller=dcp+udp://127.0.0.1:0"], "port 0 is not a slave's port"),
    (["--remote", "Controller=dcp+udp://127.0.0.1:4000", "--dcpx", "Controller=/nonexistent.dcpx"],
     "slave description not found: /nonexistent.dcpx"),
    (["--dcpx", "Controller=x.dcpx"], "--dcpx Controller: Controller is not remote"),
    (["--hard-real-time", "--real-time-factor", "10"], "--hard-real-time runs at real time"),
    (["--op-mode", "srt", "--real-time-factor", "10"], "--op-mode srt runs at real time"),
    (["--step-size", "-1"], "step size -1.0 must be > 0"),
    (["--rt-priority", "100"], "--rt-priority must be 1 .. 99"),
    (["--cpus", "0-"], "--cpus '0-': expected CPU numbers"),
])
def test_bad_hil_arguments_are_refused_before_the_run(fmu_dir, capsys, argv, message):
    assert main(["hil", "medusa_fourier", "--fmus", str(fmu_dir), *argv]) == 2
    assert message in capsys.readouterr().err


@pytest.mark.slow
def test_an_endpoint_that_does_not_answer_is_named(fmu_dir):
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as silent:  # bound, never answers
        silent.bind(("127.0.0.1", 0))
        port = silent.getsockname()[1]
        with pytest.raises(Exception, match=f"slave 127.0.0.1:{port} did not answer STC_register within 5 s"):
            run_hil("medusa_fourier", remotes=[f"Controller=dcp+udp://127.0.0.1:{port}"], factor=100.0,
                    stop_time=1.0, fmu_dir=fmu_dir)
    with pytest.raises(SystemFileError, match="is not dcp\\+udp://HOST:PORT"):
        run_hil("medusa_fourier", remotes=["Controller=dcp+udp://nowhere"], fmu_dir=fmu_dir)
