"""Co-simulation of the FMUs from SSP system files: equal to the batch engine, swappable at the
FMI boundary, equal to libcosim in Jacobi mode, and refused before the run when broken."""

import csv
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from seacosim.controllers.fourier_homing.model import fourier_law
from seacosim.orchestration.homing.batch import simulate_batch
from seacosim.orchestration.homing.results import run_homing_system
from seacosim.orchestration.shipped import SYSTEMS
from seacosim.orchestration.homing.closed_loop import HomingSetup
from seacosim.orchestration.homing.laws import law_coefficients
from seacosim.orchestration.homing.runs import CHI0_WORST
from seacosim.orchestration.algorithms import JACOBI, resolution_order
from seacosim.orchestration.instance import RunError
from seacosim.orchestration.master import run
from seacosim.fmu_build import pack_system
from seacosim.orchestration.system import Connection, SystemFileError, load_system, open_system


def system_copy(tmp_path, name, fmu_dir, edit=lambda text: text):
    """A shipped system copied to tmp_path with its FMU paths made absolute, then edited."""
    folder = tmp_path / name
    shutil.copytree(SYSTEMS[name], folder)
    ssd = folder / "SystemStructure.ssd"
    ssd.write_text(edit(ssd.read_text().replace('source="resources/', f'source="{fmu_dir}/')))
    return folder


@pytest.mark.parametrize("law, lam", [("fourier", 0.05), pytest.param("fourier", 0.50, marks=pytest.mark.slow),
                                      pytest.param("fourier", 0.95, marks=pytest.mark.slow), ("switching", None)])
def test_gauss_seidel_cosimulation_equals_batch_engine(law, lam, fmu_dir):
    system = "medusa_fourier" if law == "fourier" else "medusa_switching"
    sets = [f"Controller.lambda={lam}"] if lam is not None else []
    cosim = run_homing_system(system, sets=sets, fmu_dir=fmu_dir)
    batch = simulate_batch(law, CHI0_WORST, law_coefficients(law, lam))[0]
    assert cosim["J_ISE"] == pytest.approx(batch[0], rel=1e-9)
    assert cosim["J_E"] == pytest.approx(batch[1], rel=1e-9)
    assert cosim["t_first"] == pytest.approx(batch[2] * 0.1) and cosim["t_stay"] == pytest.approx(batch[3] * 0.1)


def test_swapping_the_law_is_one_component(fmu_dir):
    from lxml import etree

    def parts(name):
        root = etree.parse(str(SYSTEMS[name] / "SystemStructure.ssd")).getroot()
        ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription"}
        components = {c.get("name"): etree.tostring(c) for c in root.iterfind(".//ssd:Component", ns)}
        return components, etree.tostring(root.find(".//ssd:Connections", ns))

    fourier, switching = parts("medusa_fourier"), parts("medusa_switching")
    assert fourier[1] == switching[1]  # the same connections
    differing = [name for name in fourier[0] if fourier[0][name] != switching[0][name]]
    assert differing == ["Controller"]
    assert set(fourier[0]) == set(switching[0])


@pytest.mark.slow
def test_libcosim_runs_the_packed_archive_and_equals_jacobi(tmp_path, fmu_dir):
    n = 16000
    path = tmp_path / "libcosim.npy"
    archive = pack_system(SYSTEMS["medusa_fourier"], fmu_dir=fmu_dir, output=tmp_path / "medusa_fourier.ssp")
    subprocess.run([sys.executable, str(Path(__file__).with_name("libcosim_trajectory.py")),
                    str(archive), str(path), str(n)], check=True, capture_output=True)
    theirs = np.load(path)
    with open_system(archive) as system:
        columns, rows = run(system, algorithm=JACOBI)
    ours = np.array(rows)[1:, [columns.index(f"Plant.{name}") for name in ("x", "y", "psi", "u", "v", "r")]]
    assert theirs.shape == ours.shape == (n, 6)
    # relative to each signal's range: the two differ by ulps from step 2 on (libcosim steps the
    # FMUs from its own threads), which makes an elementwise ratio meaningless at zero crossings
    scale = np.max(np.abs(ours), axis=0)
    assert np.all(np.max(np.abs(theirs - ours), axis=0) / scale < 1e-9)
    J_ISE = lambda xy: np.sum(xy[:-1, 0] ** 2 + xy[:-1, 1] ** 2) * 0.1  # noqa: E731
    assert J_ISE(theirs) == pytest.approx(J_ISE(ours), rel=1e-9)


class Recorder:
    """An observer of the master: what it is told, in order."""

    def __init__(self, fail_at=None):
        self.calls, self.fail_at = [], fail_at

    def start(self, columns):
        self.calls.append(("start", tuple(columns)))

    def step(self, t, row):
        self.calls.append(("step", t, tuple(row)))
        if t == self.fail_at:
            raise RuntimeError("the observer's own failure")

    def close(self):
        self.calls.append(("close",))


def test_observers_are_told_each_completed_step_in_order_and_closed_after_a_failure(fmu_dir):
    system = load_system(SYSTEMS["medusa_fourier"], fmu_dir)
    seen = Recorder()
    columns, rows = run(system, stop_time=2.0, observers=[seen])
    assert seen.calls[0] == ("start", tuple(columns)) and seen.calls[-1] == ("close",)
    steps = seen.calls[1:-1]
    assert [call[1] for call in steps] == pytest.approx([0.1 * i for i in range(21)])
    assert np.array([call[2] for call in steps]).tolist() == np.array(rows).tolist()  # the rows the run returns
    failing = Recorder(fail_at=1.0)
    with pytest.raises(RuntimeError, match="the observer's own failure"):
        run(system, stop_time=2.0, observers=[failing])
    assert failing.calls[-1] == ("close",) and failing.calls[-2][1] == 1.0


@pytest.mark.slow
def test_jacobi_delays_the_controller_by_one_step(fmu_dir):
    system = load_system(SYSTEMS["medusa_fourier"], fmu_dir)
    columns, rows = run(system, algorithm=JACOBI, stop_time=100.0)
    data = np.array(rows)
    x, y, psi, a = (data[:, columns.index(c)] for c in ("Plant.x", "Plant.y", "Plant.psi", "Controller.a_port"))
    theta = law_coefficients("fourier", 0.05)
    law = np.array([fourier_law(*s, theta, 0.0, 0.0, -60.0, 60.0, 1)[0] for s in zip(x, y, psi)])
    assert a[1:] == pytest.approx(law[:-1], abs=1e-9)  # the command of t_i is the law at t_(i-1)
    assert np.max(np.abs(a[1:] - law[1:])) > 1.0  # and not the law at t_i
    gauss_seidel = run_homing_system("medusa_fourier", fmu_dir=fmu_dir)
    jacobi = run_homing_system("medusa_fourier", algorithm=JACOBI, fmu_dir=fmu_dir)
    print(f"\nJacobi vs Gauss-Seidel from chi0w, lambda 0.05: J_ISE {jacobi['J_ISE'] / gauss_seidel['J_ISE'] - 1:+.3%}, "
          f"J_E {jacobi['J_E'] / gauss_seidel['J_E'] - 1:+.3%}")
    assert jacobi["J_ISE"] != gauss_seidel["J_ISE"]


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda t: t.replace("ThrusterPower.fmu", "NoSuchPower.fmu"), "component Power: FMU file not found"),
        (lambda t: t.replace('startElement="Plant" startConnector="x"', 'startElement="Plnat" startConnector="x"'),
         "unknown component 'Plnat'"),
        (lambda t: t.replace('startConnector="psi" endElement="Controller" endConnector="psi"',
                             'startConnector="heading" endElement="Controller" endConnector="psi"'),
         "component Plant has no variable 'heading'"),
        (lambda t: t.replace('startElement="Plant" startConnector="u" endElement="Power" endConnector="u"',
                             'startElement="Power" startConnector="u" endElement="Plant" endConnector="u"'),
         "Power.u is a input, not an output"),
        (lambda t: t.replace('endElement="Power" endConnector="a"', 'endElement="Power" endConnector="E"'),
         "Power.E is a output, not an input"),
    ],
)
def test_broken_system_is_refused_before_the_run(tmp_path, fmu_dir, edit, message):
    folder = system_copy(tmp_path, "medusa_fourier", fmu_dir, edit)
    with pytest.raises(SystemFileError, match=message.replace("(", r"\(")):
        load_system(folder)
    done = subprocess.run([sys.executable, "-m", "seacosim.cli", "run", str(folder)], capture_output=True, text=True)
    assert done.returncode != 0 and message in done.stderr


def test_type_mismatch_is_refused(tmp_path, fmu_dir):
    from seacosim.orchestration.system import check_connections

    folder = system_copy(tmp_path, "medusa_fourier", fmu_dir, lambda t: t.replace(
        'startElement="Plant" startConnector="x" endElement="Controller" endConnector="x"',
        'startElement="Plant" startConnector="x" endElement="Controller" endConnector="failed_thruster"'))
    with pytest.raises(SystemFileError, match="failed_thruster is a parameter"):
        load_system(folder)
    # none of the shipped FMUs has an Integer input: make the controller's x one
    system = load_system(SYSTEMS["medusa_fourier"], fmu_dir)
    next(v for v in system.components["Controller"].model.modelVariables if v.name == "x").type = "Integer"
    with pytest.raises(SystemFileError, match="type Real does not match Integer"):
        check_connections(system)


def test_algebraic_loop_is_refused_under_gauss_seidel(tmp_path, fmu_dir):
    # Power.P (W) into Controller.x (m): a system file with it is refused for its units, so the loop
    # is made on the loaded system
    system = load_system(system_copy(tmp_path, "medusa_fourier", fmu_dir))
    system.connections = [Connection("Power", "P", "Controller", "x") if (c.target, c.input) == ("Controller", "x")
                          else c for c in system.connections]
    with pytest.raises(SystemFileError, match="algebraic loop under Gauss-Seidel: Plant -> Power -> Controller -> Plant"):
        resolution_order(system)
    columns, rows = run(system, algorithm=JACOBI, stop_time=1.0)  # Jacobi has no loop to resolve
    assert len(rows) == 11


def test_unconnected_input_is_warned(tmp_path, fmu_dir):
    folder = system_copy(tmp_path, "medusa_fourier", fmu_dir, lambda t: t.replace(
        '<ssd:Connection startElement="Plant" startConnector="r" endElement="Power" endConnector="r"/>', ""))
    system = load_system(folder)
    assert any("input Power.r is not connected" in w for w in system.warnings)


def test_fmu_failure_midway_keeps_the_results_and_names_the_fmu(tmp_path, fmu_dir):
    output = tmp_path / "run.csv"
    # thrust 280 times the paper's: the Euler step diverges within a second. The FMU refuses
    # its non-finite state (doStep) or a non-finite feedthrough output (a read), or the master
    # the first non-finite output it reads
    with pytest.raises(RunError, match=r"FMU (Plant|Power) failed (at t = [0-9.]+ s )?with status "
                                       r"(Discard: .*non-finite|Error: .*the model gives a non-finite \w+ = (inf|nan|-inf)|"
                                       r"Error: .*output (Plant|Power)\.\w+ is (inf|nan|-inf))") \
            as error:
        run_homing_system("medusa_fourier", sets=["Plant.K=1"], output=output, fmu_dir=fmu_dir)
    assert error.value.time > 0.0
    with open(output) as f:
        rows = list(csv.reader(f))
    assert rows[0][0] == "time"
    values = np.array(rows[1:], dtype=float)
    assert np.all(np.isfinite(values))  # every row kept is a result, none reads inf or nan
    assert error.value.time - 0.1 - 1e-9 <= values[-1, 0] <= error.value.time
    assert len(values) == round(values[-1, 0] / 0.1) + 1  # t_0 .. the last finite row, none missing


def test_cli_run_writes_cross_check_csv_plot_and_metrics(tmp_path, fmu_dir):
    output, plot = tmp_path / "run.csv", tmp_path / "run.png"
    done = subprocess.run(
        [sys.executable, "-m", "seacosim.cli", "run", "medusa_fourier", "--set", "Controller.lambda=0.5",
         "--stop-time", "200", "--output", str(output), "--plot", str(plot), "--json", "--fmus", str(fmu_dir)],
        capture_output=True, text=True, check=True,
    )
    import json

    metrics = json.loads(done.stdout.strip().splitlines()[-1])
    assert set(metrics) == {"J_ISE", "J_E", "t_first", "t_stay", "R_f"}
    header = output.read_text().splitlines()[0]
    assert header.startswith('"time","') and '"Plant.x"' in header
    assert plot.stat().st_size > 10_000
    batch = simulate_batch("fourier", CHI0_WORST, law_coefficients("fourier", 0.5),
                           setup=HomingSetup(n_steps=2000))
    assert metrics["J_ISE"] == pytest.approx(batch[0, 0], rel=1e-9)


@pytest.mark.parametrize("argv, message", [
    (["--set", "Controller.nope=1"], "Controller has no parameter 'nope'"),
    (["--set", "Controller.lambda=abc"], "is not a number"),
    (["--set", "Controller.lambda=0.33", "--stop-time", "1"], "FMU Controller failed at t = 0 s"),
])
def test_cli_run_reports_bad_input(argv, message, fmu_dir):
    done = subprocess.run([sys.executable, "-m", "seacosim.cli", "run", "medusa_fourier", "--fmus", str(fmu_dir), *argv],
                          capture_output=True, text=True)
    assert done.returncode == 2 and message in done.stderr


@pytest.mark.parametrize("argv, message", [
    (["--set", "Controller.lambda=0.33"], "lambda 0.33 has no row in table_b8.csv"),  # the FMU, initialising
    (["--set", "Plant.a_min=50", "--set", "Plant.a_max=40"], "a_min = 50.0 exceeds a_max = 40.0"),  # its initialize
    (["--set", "Plant.a_max=1e308"], "a_max = '1e308' is outside [-100, 100]"),  # the master, before the FMU
    (["--set", "Plant.K=1"], "non-finite"),  # midway: the thrust diverges within a second
])
def test_a_refusal_is_said_once_on_the_error_line(argv, message, fmu_dir):
    """The run's error line says the refusal, and stderr says it nowhere else (the FMU still
    logs it, for a host that reads only the log: test_fmus); the status is not said twice."""
    done = subprocess.run([sys.executable, "-m", "seacosim.cli", "run", "medusa_fourier", "--fmus", str(fmu_dir),
                           "--stop-time", "10", *argv], capture_output=True, text=True)
    assert done.returncode == 2 and done.stderr.count(message) == 1
    last = done.stderr.strip().splitlines()[-1]
    assert last.startswith("seacosim run: error: ") and message in last and "[Error]" not in last


def test_an_error_logged_in_a_call_the_fmu_does_not_refuse_is_echoed_after_the_step(capsys):
    from types import SimpleNamespace

    from seacosim.orchestration.observers import HeldErrors

    plant = SimpleNamespace(name="Plant", held_errors=["[Error] x0 is not taken"])
    observer = HeldErrors({"Plant": plant})
    observer.step(0.1, [])
    observer.step(0.2, [])
    assert capsys.readouterr().err == "Plant: [Error] x0 is not taken\n" and plant.held_errors == []


def test_gauss_seidel_reads_a_component_first_only_where_a_component_before_it_takes_its_outputs(fmu_dir):
    """medusa_fourier: the controller needs the plant's pose before the plant's inputs are set;
    nobody takes the power model's outputs, so it is read once, after its inputs."""
    from seacosim.orchestration.algorithms import GaussSeidel

    calls = []
    GaussSeidel(load_system(SYSTEMS["medusa_fourier"], fmu_dir)).exchange(
        lambda name: calls.append(("read", name)), lambda name: calls.append(("write", name)))
    assert calls == [("read", "Plant"), ("write", "Controller"), ("read", "Controller"), ("write", "Plant"),
                     ("read", "Plant"), ("write", "Power"), ("read", "Power")]


def test_the_step_calls_of_fmi2_fmus_go_to_their_library_and_give_what_fmpy_gives(fmu_dir):
    """step_calls.DirectCalls (FMI 2.0, Reals) reads, sets and steps as fmpy's own calls do; an
    FMI 3.0 instance keeps its driver's calls; a refused call raises fmpy's FMICallException."""
    from fmpy.fmi1 import FMICallException

    from seacosim.orchestration.instance import Instance
    from seacosim.orchestration.step_calls import DirectCalls, InstanceCalls, step_calls

    for system, kind in (("medusa_fourier", DirectCalls), ("medusa_fourier_fmi3", InstanceCalls)):
        plant = Instance(load_system(SYSTEMS[system], fmu_dir).components["Plant"])
        try:
            plant.fmu.setupExperiment(startTime=0.0)
            plant.fmu.enterInitializationMode()
            plant.fmu.exitInitializationMode()
            calls = step_calls(plant, ["a_port", "a_starboard"])
            assert type(calls) is kind
            calls.set([40.0, 0.0])
            calls.do_step(0.0, 0.1)
            outputs = plant.get_outputs()
            assert calls.get() == [outputs[v.name] for v in plant.outputs]
            assert outputs["a_port_applied"] == 40.0 and outputs["u"] > 0.0
            with pytest.raises(FMICallException):
                calls.do_step(0.0, -0.1)  # a negative step size: refused by the FMU
        finally:
            plant.free()


@pytest.mark.parametrize(("argv", "message", "not_named"), [
    (["--stop-time", "-5"], "stop time -5.0 must be after start time 0.0", "step size"),
    (["--step-size", "-0.1"], "step size -0.1 must be > 0", "stop time"),
])
def test_a_bad_run_length_names_exactly_the_wrong_item(argv, message, not_named, fmu_dir, capsys):
    from seacosim.cli import main

    assert main(["run", "medusa_fourier", "--fmus", str(fmu_dir), *argv]) == 2
    error = capsys.readouterr().err
    assert message in error and not_named not in error


def test_a_metric_that_is_zero_but_for_rounding_prints_as_zero(capsys):
    from seacosim.cli import _print_metrics

    _print_metrics({"gain_over_vectored": -8.881784197001252e-16, "J_ISE": 5100577.123456789, "t_first": None})
    printed = capsys.readouterr().out.splitlines()
    assert printed == ["  gain_over_vectored 0.0", "  J_ISE    5100577.123456789", "  t_first  never"]


def test_a_refused_parameter_ends_the_run_before_its_first_step_saying_it_once(fmu_dir, capsys):
    """lambda 0.33 has no row in Table B.8: the FMU logs it as it takes the value, and the run
    ends there (as validate does), not at the first step the FMU refuses for it, and the error
    line says it once, without the interpreter report of the FMU's start."""
    from seacosim.cli import main

    assert main(["run", "medusa_fourier", "--fmus", str(fmu_dir), "--set", "Controller.lambda=0.33"]) == 2
    error = capsys.readouterr().err.strip().splitlines()[-1]
    assert error.startswith("seacosim run: error: FMU Controller failed at t = 0 s")
    assert error.count("lambda 0.33 has no row") == 1
    assert "[OK]" not in error and "doStep at t =" not in error
