"""What the master refuses before a run, naming the item (two drivers of one input, SSD
connector types, times and steps, Integer and Boolean values, --set on a connected input),
what `validate` refuses alike, and how results leave a run: whole rows, flushed, kept on
SIGTERM, never a NaN printed as a number."""

import csv
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from seacosim.cli import main
from seacosim.orchestration import workdirs
from seacosim.orchestration.system import SystemFileError, apply_overrides, load_system
from seacosim.orchestration.master import run

from test_cosim import system_copy


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.replace('<ssd:Connection startElement="Plant" startConnector="u" endElement="Power" endConnector="u"/>',
                         '<ssd:Connection startElement="Plant" startConnector="u" endElement="Power" endConnector="u"/>'
                         '<ssd:Connection startElement="Plant" startConnector="v" endElement="Power" endConnector="u"/>'),
     "input Power.u has two connections, from Plant.u and from Plant.v"),
    (lambda t: t.replace('<ssd:Connector name="a" kind="input"><ssc:Real/>', '<ssd:Connector name="a" kind="input"><ssc:Integer/>'),
     "component Power: SSD connector 'a' is declared Integer, the FMU's variable is Real"),
    (lambda t: t.replace('<ssd:Connector name="P" kind="output">', '<ssd:Connector name="P" kind="input">'),
     "component Power: SSD connector 'P' is declared input, the FMU's variable is a output"),
    (lambda t: t.replace('<ssd:Connector name="E" kind="output">', '<ssd:Connector name="Energy" kind="output">'),
     "component Power: SSD connector 'Energy': ThrusterPower.fmu has no such variable"),
    (lambda t: t.replace('stopTime="1600"', 'stopTime="INF"'), "DefaultExperiment stopTime = 'INF' is not finite"),
    (lambda t: t.replace('baseStepSize="0.1"', 'baseStepSize="nan"'), "baseStepSize = 'nan' is not finite"),
    (lambda t: t.replace('baseStepSize="0.1"', 'baseStepSize="0.3"'), "step size 0.3 s does not divide the run"),
])
def test_broken_system_is_refused_naming_the_item(tmp_path, fmu_dir, edit, message):
    folder = system_copy(tmp_path, "medusa_fourier", fmu_dir, edit)
    with pytest.raises(SystemFileError) as error:
        system = load_system(folder)
        run(system)  # what the loader passes, the run refuses before any FMU is instantiated
    assert message in str(error.value)
    assert main(["validate", str(folder), "--fmus", str(fmu_dir)]) == 1  # validate refuses it alike


@pytest.mark.parametrize("value, message", [
    ("1.99", "is not a 32-bit integer"), ("2.9", "is not a 32-bit integer"),
    ("4294967298", "is not a 32-bit integer"), ("7", "is outside ["), ("NaN", "is not finite"),
])
def test_integer_parameters_are_not_truncated_or_wrapped(tmp_path, fmu_dir, value, message):
    folder = system_copy(tmp_path, "medusa_fourier", fmu_dir)
    ssv = folder / "fourier.ssv"
    # a Real value for the Integer parameter (an SSV's Integer element is schema-checked by fmpy):
    # refused for its type, whatever the value
    ssv.write_text(ssv.read_text().replace('name="failed_thruster"><ssv:Integer value="1"/>',
                                           f'name="failed_thruster"><ssv:Real value="{value}"/>'))
    with pytest.raises(SystemFileError, match=r"component Controller: parameter failed_thruster \(fourier.ssv\) is "
                                              r"given as ssv:Real; the FMU's variable is Integer"):
        load_system(folder)
    system = load_system(system_copy(tmp_path / "b", "medusa_fourier", fmu_dir))
    with pytest.raises(SystemFileError, match=message.replace("[", r"\[")):
        apply_overrides(system, [f"Plant.failed_thruster={value}"])


def test_set_on_a_connected_input_is_refused(fmu_dir):
    done = subprocess.run([sys.executable, "-m", "seacosim.cli", "run", "medusa_fourier", "--fmus", str(fmu_dir),
                           "--set", "Power.u=1.0"], capture_output=True, text=True)
    assert done.returncode == 2
    assert "Power.u is connected to Plant.u" in done.stderr and "Traceback" not in done.stderr


@pytest.mark.parametrize("options, message", [
    (["--step-size", "0.3", "--stop-time", "1"], "step size 0.3 s does not divide the run from 0 to 1 s"),
    (["--stop-time", "nan"], "stop time nan is not finite"),
    (["--step-size", "inf"], "step size inf is not finite"),
])
def test_times_and_steps_are_checked_before_any_fmu_runs(fmu_dir, options, message, capsys):
    assert main(["run", "medusa_fourier", "--fmus", str(fmu_dir), *options]) == 2
    assert message in capsys.readouterr().err


def test_a_non_finite_result_is_an_error_and_json_stays_json(fmu_dir, capsys):
    assert main(["run", "medusa_fourier", "--fmus", str(fmu_dir), "--set", "Plant.K=1", "--json"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""  # nothing half-printed on stdout
    assert "is inf" in captured.err or "non-finite" in captured.err
    assert main(["run", "medusa_fourier", "--fmus", str(fmu_dir), "--stop-time", "5", "--json"]) == 0
    out = capsys.readouterr().out
    json.loads(out)  # stdout holds the JSON object only: warnings and FMU logs go to stderr
    assert len(out.strip().splitlines()) == 1


def test_lambda_outside_0_1_is_refused_for_every_law(capsys):
    for argv in (["simulate", "--law", "fourier", "--lambda", "1.5"], ["simulate", "--law", "switching", "--lambda", "-0.1"],
                 ["compare-mpc", "--lambdas", "0.5,2"]):
        assert main(argv) == 2
        assert "must lie in [0, 1]" in capsys.readouterr().err


def test_a_coefficient_table_with_infinite_values_is_refused(tmp_path):
    from seacosim.controllers.fourier_homing.coefficients import TABLE_B8, load_table

    broken = tmp_path / "table.csv"
    broken.write_text(Path(TABLE_B8).read_text().replace("0.05,", "0.05,inf,", 1).replace(",inf,", ",inf,", 1))
    lines = Path(TABLE_B8).read_text().splitlines()
    data = [i for i, line in enumerate(lines) if line[:1].isdigit()]
    fields = lines[data[0]].split(",")
    fields[3] = "inf"
    lines[data[0]] = ",".join(fields)
    broken.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match="holds a value that is not finite"):
        load_table(broken)


def _stream_run(fmu_dir, output, stop_time):
    return subprocess.Popen([sys.executable, "-m", "seacosim.cli", "run", "medusa_fourier", "--fmus", str(fmu_dir),
                             "--stop-time", str(stop_time), "--output", str(output)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _whole_rows(path):
    text = path.read_text()
    assert text.endswith("\n")  # a complete last row
    rows = list(csv.reader(text.splitlines()))
    assert all(len(row) == len(rows[0]) for row in rows)
    return rows


@pytest.mark.parametrize("signum, status, message", [(signal.SIGTERM, 143, "terminated (SIGTERM or SIGHUP)"),
                                                     (signal.SIGHUP, 143, "terminated (SIGTERM or SIGHUP)"),
                                                     (signal.SIGINT, 130, "interrupted")])
@pytest.mark.slow
def test_result_csv_is_flushed_while_running_and_kept_on_a_signal(tmp_path, fmu_dir, signum, status, message):
    output = tmp_path / "run.csv"
    process = _stream_run(fmu_dir, output, 1_000_000)  # far longer than the test waits
    try:
        deadline = time.monotonic() + 120
        while (not output.is_file() or len(output.read_bytes().splitlines()) < 3) and time.monotonic() < deadline:
            time.sleep(0.2)
        first = len(_whole_rows(output))
        time.sleep(2.5)  # at least two flushes' worth of wall time
        second = len(_whole_rows(output))
        assert second > first > 1  # rows reach the disk during the run, not at its end
        process.send_signal(signum)
        _, err = process.communicate(timeout=60)
    finally:
        process.kill()
    assert process.returncode == status and message in err and "Traceback" not in err
    rows = _whole_rows(output)
    assert len(rows) >= second
    times = [float(r[0]) for r in rows[1:]]
    assert times == pytest.approx([0.1 * i for i in range(len(times))])


def test_extraction_folders_of_a_killed_run_are_removed_by_the_next(fmu_dir, tmp_path):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()  # a process id that no longer runs
    stale = Path(tempfile.gettempdir()) / f"seacosim_fmu_{dead.pid}_leftover"
    stale.mkdir(exist_ok=True)
    (stale / "binaries").mkdir(exist_ok=True)
    mine = Path(workdirs.private_dir("fmu"))  # this process's: kept
    try:
        system = load_system(system_copy(tmp_path, "medusa_fourier", fmu_dir))
        assert not stale.exists() and mine.exists()
        run(system, stop_time=0.2)
    finally:
        mine.rmdir()


def test_substeps_have_an_upper_bound(tmp_path, fmu_dir, capsys):
    system = load_system(system_copy(tmp_path, "medusa_fourier", fmu_dir))
    with pytest.raises(SystemFileError, match=r"parameter substeps = '100000' is outside \[1, 10000\]"):
        apply_overrides(system, ["Plant.substeps=100000"])
    assert main(["simulate", "--law", "switching", "--substeps", "100000"]) == 2
    assert "--substeps must lie in [1, 10000]" in capsys.readouterr().err


@pytest.mark.parametrize("output", ["/dev/full", "{tmp}/a_file/run.csv"])
def test_an_output_that_cannot_be_written_is_one_line(tmp_path, fmu_dir, output):
    (tmp_path / "a_file").write_text("not a folder")
    done = subprocess.run([sys.executable, "-m", "seacosim.cli", "run", "medusa_fourier", "--fmus", str(fmu_dir),
                           "--stop-time", "2", "--output", output.format(tmp=tmp_path)], capture_output=True, text=True)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    lines = [line for line in done.stderr.splitlines() if line.startswith("seacosim run: error:")]
    assert len(lines) == 1 and ("not a regular file" in lines[0] or "its folder cannot be made" in lines[0])


@pytest.mark.slow
def test_a_long_run_does_not_grow_in_memory(tmp_path, fmu_dir):
    """Rows are spooled to a temporary file, not held: ten times the steps, the same peak of
    Python allocations (lists of floats would take about 2 MB more here)."""
    import tracemalloc

    peaks = []
    for k, stop_time in enumerate((50.0, 50.0, 500.0)):  # the first warms up (imports, caches)
        system = load_system(system_copy(tmp_path / str(k), "medusa_fourier", fmu_dir))
        tracemalloc.start()
        columns, rows = run(system, stop_time=stop_time, output=tmp_path / f"{k}.csv")
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
        assert rows.shape == (round(stop_time / 0.1) + 1, len(columns))
    assert peaks[2] - peaks[1] < 500_000, peaks


@pytest.mark.parametrize("argv, message", [
    (["simulate", "--law", "switching", "--tf", "inf"], "T_f (--tf) must be finite"),
    (["hil", "medusa_fourier", "--deadline", "-1"], "--deadline must be > 0 s"),
    (["run", "medusa_fourier", "--stop-time", "1", "--output", "/proc/version"], "result file /proc/version"),
])
def test_bad_options_end_in_one_line(argv, message, fmu_dir, capsys):
    assert main([*argv, *(["--fmus", str(fmu_dir)] if argv[0] != "simulate" else [])]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]


def test_an_interrupt_inside_compiled_code_is_an_interrupt(monkeypatch, capsys):
    """numba wraps an exception raised in a callback as SystemError; the cause is still Ctrl-C."""
    from seacosim import cli

    def compiled(args):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as interrupt:
            raise SystemError("returned a result with an exception set") from interrupt

    monkeypatch.setattr(cli, "cmd_demo", compiled)
    parser = cli.build_parser()
    monkeypatch.setattr(cli, "build_parser", lambda: parser)
    parser._subparsers._group_actions[0].choices["demo"].set_defaults(func=compiled)
    assert main(["demo"]) == 130
    assert "interrupted" in capsys.readouterr().err


class WorkStarted(BaseException):
    """Raised where a command's work would begin (not an Exception: main() lets it through)."""


# where each command's work begins: an FMU's instantiation (every co-simulation, hil's local
# components too: master.held), the homing runs, the LUT search, the GA, the Tortuga fit
WORK = ["seacosim.orchestration.master.Instance",
        "seacosim.orchestration.homing.runs.simulate_one", "seacosim.orchestration.homing.batch.simulate_batch",
        "seacosim.controllers.tortuga_steering.lut_search.generate", "seacosim.orchestration.homing.design.optimise",
        "seacosim.orchestration.homing.design_all.design_all", "seacosim.orchestration.tortuga.identify.fit",
        "seacosim.orchestration.tortuga.identify.residuals"]


def _forbid_the_work(monkeypatch):
    def started(*args, **kwargs):
        raise WorkStarted

    for target in WORK:
        monkeypatch.setattr(target, started)


@pytest.mark.parametrize("argv", [
    ["run", "medusa_fourier", "--stop-time", "1"], ["simulate", "--law", "switching", "--tf", "1"],
    ["simulate", "--law", "switching", "--tf", "1", "--engine", "batch"], ["lut", "--output", "{tmp}/lut.npz"],
    ["optimise", "--lambda", "0.5", "--generations", "1", "--checkpoint", "{tmp}/c.npz"],
    ["compare-mpc", "--lambdas", "0.05"], ["tortuga-identify", "--maxiter", "0", "--output", "{tmp}/set.json"],
])
def test_the_work_of_each_command_is_where_the_refusal_test_forbids_it(argv, fmu_dir, tmp_path, monkeypatch):
    """The up-front test below is only as good as WORK: a valid command of each kind meets it."""
    argv = [a.format(tmp=tmp_path) for a in argv]
    _forbid_the_work(monkeypatch)
    with pytest.raises(WorkStarted):
        main([*argv, *(["--fmus", str(fmu_dir)] if argv[0] in ("run", "compare-mpc") else [])])


@pytest.mark.parametrize("argv, message", [
    (["run", "medusa_fourier", "--stop-time", "1e-10"], "does not divide the run"),  # no step at all
    (["run", "medusa_fourier", "--stop-time", "1e20"], "more than 1e+09"),
    (["run", "medusa_fourier", "--stop-time", "1e308"], "more than 1e+09"),
    (["run", "medusa_fourier", "--stop-time", "10", "--step-size", "1e-300"], "more than 1e+09"),
    (["simulate", "--law", "switching", "--tf", "1e300"], "more than 1e9 steps"),
    (["run", "medusa_fourier", "--R-f", "0"], "--R-f must be > 0"),
    (["run", "medusa_fourier", "--plot", "{tmp}/figure"], "the name must end in .png or .pdf or .svg"),
    (["lut", "--output", "{tmp}/lut.txt"], "the name must end in .npz"),
    (["optimise", "--lambda", "0.5", "--checkpoint", "{tmp}/fifo"], "not a regular file"),
    (["run", "medusa_fourier", "--output", "{tmp}/fifo"], "not a regular file"),  # a pipe would block the run
    (["compare-mpc", "--lambdas", "0.33"], "lambda 0.33 has no row"),
    (["hil", "medusa_fourier", "--remote", "Controller=dcp+udp://127.0.0.1:4000",
      "--remote", "Controller=dcp+udp://127.0.0.1:4001"], "Controller is given twice"),
    (["tortuga-identify", "--maxiter", "-1"], "--maxiter must be >= 0"),
    (["optimise", "--lambda", "0.5", "--tolerance", "inf"], "--tolerance must be finite"),
])
def test_abuse_found_by_the_adversarial_pass_is_refused_up_front(argv, message, fmu_dir, tmp_path, capsys,
                                                                 monkeypatch):
    os.mkfifo(tmp_path / "fifo")
    argv = [a.format(tmp=tmp_path) for a in argv]
    _forbid_the_work(monkeypatch)  # refused, not computed first
    assert main([*argv, *(["--fmus", str(fmu_dir)] if argv[0] in ("run", "hil", "compare-mpc") else [])]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err
    assert (tmp_path / "fifo").exists() and not (tmp_path / "fifo").is_file()  # never replaced


def test_two_runs_into_one_result_file_do_not_mix(fmu_dir, tmp_path):
    output = tmp_path / "same.csv"
    first = _stream_run(fmu_dir, output, 1_000_000)
    try:
        deadline = time.monotonic() + 120
        while (not output.is_file() or output.stat().st_size == 0) and time.monotonic() < deadline:
            time.sleep(0.2)
        second = subprocess.run([sys.executable, "-m", "seacosim.cli", "run", "medusa_fourier", "--fmus", str(fmu_dir),
                                 "--stop-time", "1", "--output", str(output)], capture_output=True, text=True)
        assert second.returncode == 2 and "another run is writing it" in second.stderr
    finally:
        first.send_signal(signal.SIGTERM)
        first.communicate(timeout=60)
    _whole_rows(output)


@pytest.mark.slow
def test_reach_times_are_on_the_runs_clock(tmp_path, fmu_dir):
    from seacosim.orchestration.homing.results import run_homing_system

    shifted = system_copy(tmp_path, "medusa_fourier", fmu_dir, lambda t: t.replace('startTime="0"', 'startTime="5"'))
    late = run_homing_system(shifted, stop_time=1605.0)
    on_time = run_homing_system("medusa_fourier", fmu_dir=fmu_dir)
    assert late["t_first"] == pytest.approx(on_time["t_first"] + 5.0)
    assert late["J_ISE"] == pytest.approx(on_time["J_ISE"], rel=1e-12)


def test_validate_refuses_an_fmu_the_run_would_refuse(tmp_path, fmu_dir, capsys):
    import shutil
    import zipfile

    fmu = tmp_path / "ThrusterPower.fmu"
    shutil.copy(Path(fmu_dir) / "ThrusterPower.fmu", fmu)
    with zipfile.ZipFile(fmu, "a") as archive:
        archive.writestr("../../outside.txt", "escape")
    assert main(["validate", str(fmu)]) == 1
    assert "would be extracted outside the archive's folder" in capsys.readouterr().out
    folder = system_copy(tmp_path / "system", "medusa_fourier", tmp_path)  # its Power is that FMU
    for name in ("MedusaPlant.fmu", "FourierHoming.fmu"):
        shutil.copy(Path(fmu_dir) / name, tmp_path / name)
    with pytest.raises(SystemFileError, match="component Power|would be extracted outside"):
        load_system(folder)


@pytest.mark.parametrize("how", ["path", "hard link", "symbolic link"])
@pytest.mark.parametrize("target", ["SystemStructure.ssd", "chi0w.ssv", "FourierHoming.fmu", "scenario.png"])
def test_an_output_onto_a_file_the_run_reads_is_refused_and_the_file_kept(fmu_dir, tmp_path, capsys, target, how):
    """--output (or --plot) onto the SSD, an SSV, an FMU or the scenario the run reads, by its
    path or through a link: refused before the run, naming it, the file unchanged."""
    import shutil

    from seacosim.cli import main
    from seacosim.orchestration.shipped import SYSTEMS

    system, fmus = tmp_path / "medusa", tmp_path / "fmus"
    shutil.copytree(SYSTEMS["medusa_fourier"], system)
    shutil.copytree(fmu_dir, fmus)
    scenario = tmp_path / "scenario.png"  # a scenario's name is free; a figure's must end in .png
    scenario.write_text("version: 1\nevents:\n  - {time: 0.5, set: Plant.current_y, value: -0.03}\n")
    path = {"FourierHoming.fmu": fmus / target, "scenario.png": scenario}.get(target, system / target)
    before = path.read_bytes()
    given = {"path": path, "hard link": tmp_path / "hard.png", "symbolic link": tmp_path / "soft.png"}[how]
    if how == "hard link":
        os.link(path, given)
    elif how == "symbolic link":
        given.symlink_to(path)
    option = "--plot" if given.suffix == ".png" else "--output"
    assert main(["run", str(system), "--fmus", str(fmus), "--stop-time", "1", option, str(given),
                 "--scenario", str(scenario)]) == 2
    assert f"{option} {given}: the command reads that file; it would be overwritten" in capsys.readouterr().err
    assert path.read_bytes() == before


def test_two_outputs_of_one_file_and_a_description_onto_its_fmu_are_refused(fmu_dir, tmp_path, capsys):
    from seacosim.cli import main

    figure = tmp_path / "run.png"
    assert main(["run", "medusa_fourier", "--fmus", str(fmu_dir), "--stop-time", "1", "--output", str(figure),
                 "--plot", str(figure)]) == 2
    assert f"--output {figure}: --plot writes that file too" in capsys.readouterr().err
    assert not figure.exists()
    fmu = tmp_path / "FourierHoming.fmu"
    fmu.write_bytes((Path(fmu_dir) / "FourierHoming.fmu").read_bytes())
    link = tmp_path / "described.dcpx"
    os.link(fmu, link)
    assert main(["serve", str(fmu), "--listen", "dcp+udp://127.0.0.1:0", "--describe", str(link)]) == 2
    assert f"--describe {link}: the command reads that file; it would be overwritten" in capsys.readouterr().err
    assert fmu.read_bytes() == (Path(fmu_dir) / "FourierHoming.fmu").read_bytes()


def test_validate_refuses_what_the_fmus_refuse_at_initialisation_as_run_does(tmp_path, fmu_dir, capsys):
    """lambda 0.051 is in [0, 1] but has no row in Table B.8: the FourierHoming FMU refuses it
    when initialised; validate initialises every component as run does, so both refuse it."""
    folder = system_copy(tmp_path, "medusa_fourier", fmu_dir)
    ssv = folder / "fourier.ssv"
    ssv.write_text(ssv.read_text().replace('<ssv:Real value="0.05"/>', '<ssv:Real value="0.051"/>'))
    assert main(["validate", str(folder), "--fmus", str(fmu_dir)]) == 1
    validated = capsys.readouterr().out
    assert main(["run", str(folder), "--fmus", str(fmu_dir), "--stop-time", "1"]) == 2
    ran = capsys.readouterr().err
    assert "FMU Controller failed at t = 0 s" in validated and "lambda 0.051" in validated
    assert "FMU Controller failed at t = 0 s" in ran and "lambda 0.051" in ran
    assert main(["validate", str(system_copy(tmp_path / "good", "medusa_fourier", fmu_dir)), "--fmus",
                 str(fmu_dir)]) == 0


INTERRUPTED_IMPORT = '''
import os, signal, sys

class Interrupt:  # Ctrl-C while numpy's C code imports datetime, which numpy reports as an ImportError
    def find_spec(self, name, path, target=None):
        if name == "datetime":
            os.kill(os.getpid(), signal.SIGINT)
        return None

sys.meta_path.insert(0, Interrupt())
from seacosim.entry import main
sys.exit(main(["run", "medusa_fourier"]))
'''


def test_ctrl_c_lost_inside_an_import_is_still_one_line_and_exit_130():
    """numpy turns a KeyboardInterrupt inside its C import of datetime into an ImportError that
    names neither: the entry point's handler records the signal, so the command still says it
    was interrupted (before: the ImportError's traceback, exit 1)."""
    done = subprocess.run([sys.executable, "-c", INTERRUPTED_IMPORT], capture_output=True, text=True, timeout=120)
    assert (done.returncode, done.stderr) == (130, "seacosim: interrupted while starting\n")
