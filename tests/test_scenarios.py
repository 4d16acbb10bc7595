"""Scenario files: time-stamped events applied by the master, equal to what the FMUs' own
parameters give, logged in the results, and refused before the run when they cannot apply."""

import csv
import json
import os
from pathlib import Path

import numpy as np
import pytest

from seacosim.cli import main
from seacosim.controllers.fourier_homing.model import fourier_law
from seacosim.orchestration.cosim import run_system
from seacosim.orchestration.scenario import MAX_BYTES
from seacosim.orchestration.homing.laws import law_coefficients


def scenario_file(tmp_path, text, name="scenario.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.slow
def test_thruster_failing_at_300_s_equals_the_plants_fault_time(tmp_path, fmu_dir):
    # the law drives the starboard thruster (as for a failed portside one), so the fault stops the vehicle
    law = ["Controller.failed_thruster=2"]
    scenario = scenario_file(tmp_path, "version: 1\nevents:\n  - {time: 300, set: Plant.failed_thruster, value: 1}\n")
    evented = run_system("medusa_fourier", sets=law + ["Plant.failed_thruster=0"], stop_time=600.0, fmu_dir=fmu_dir,
                         scenario=scenario)
    own = run_system("medusa_fourier", sets=law + ["Plant.fault_time=300"], stop_time=600.0, fmu_dir=fmu_dir)
    assert evented.columns == own.columns
    a, b = np.array(evented.rows), np.array(own.rows)
    assert np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b))) <= 1e-12
    assert evented.events == [{"time": 300.0, "component": "Plant", "variable": "failed_thruster", "action": "set",
                               "value": 1.0}]
    healthy = run_system("medusa_fourier", sets=law + ["Plant.failed_thruster=0"], stop_time=600.0, fmu_dir=fmu_dir)
    u = evented.columns.index("Plant.u")
    assert abs(np.array(healthy.rows)[-1, u]) > 0.05 and abs(b[-1, u]) < 0.01  # without thrust it stops


def test_a_thruster_failing_midway_draws_no_power_from_then_on(tmp_path, fmu_dir):
    """The shipped systems feed the power model the command the plant's thruster acts on
    (Plant.a_port_applied), so once the working port thruster fails only the hotel power P_p is
    drawn (the L-model's loss at a = 0 and u = 0.5 m/s is 0.45 mW), while the law goes on
    commanding it."""
    from seacosim.fmus.thruster_power.model import PowerParams

    scenario = scenario_file(tmp_path, "version: 1\nevents:\n  - {time: 50, set: Plant.failed_thruster, value: 2}\n")
    run = run_system("medusa_fourier", stop_time=100.0, fmu_dir=fmu_dir, scenario=scenario)
    rows, column = np.array(run.rows), run.columns.index
    before, after = rows[:, 0] < 50.0, rows[:, 0] >= 50.0
    P, command = rows[:, column("Power.P")], rows[:, column("Controller.a_port")]
    assert np.all(np.abs(command[after]) > 1.0)  # still commanded
    assert np.all(rows[after, column("Plant.a_port_applied")] == 0.0)
    assert np.all(np.abs(P[after] - PowerParams().P_p) < 1e-3)
    assert P[0] > PowerParams().P_p + 20.0 and P[before].mean() > PowerParams().P_p + 5.0  # it drew power while it worked
    baseline = run_system("medusa_fourier", stop_time=100.0, fmu_dir=fmu_dir)
    E = run.columns.index("Power.E")
    assert rows[-1, E] < np.array(baseline.rows)[-1, E] - 100.0


def test_bias_override_and_release_reach_the_controller(tmp_path, fmu_dir):
    scenario = scenario_file(tmp_path, """version: 1
events:
  - {time: 10, bias: Controller.x, value: 25.0}
  - {time: 20, override: Controller.psi, value: 1.0}
  - {time: 30, release: Controller.x}
""")
    result = run_system("medusa_fourier", stop_time=40.0, fmu_dir=fmu_dir, scenario=scenario)
    data = np.array(result.rows)
    col = {name: result.columns.index(name) for name in ("time", "Plant.x", "Plant.y", "Plant.psi", "Controller.a_port")}
    theta = law_coefficients("fourier", 0.05)
    for t, dx, psi in ((5.0, 0.0, None), (15.0, 25.0, None), (25.0, 25.0, 1.0), (35.0, 0.0, 1.0)):
        row = data[int(round(t / 0.1))]
        heading = row[col["Plant.psi"]] if psi is None else psi
        expected = fourier_law(row[col["Plant.x"]] + dx, row[col["Plant.y"]], heading, theta, 0, 0, -60, 60, 1)[0]
        assert row[col["Controller.a_port"]] == pytest.approx(expected, abs=1e-9), t
    assert [e["action"] for e in result.events] == ["bias", "override", "release"]


def test_noise_is_reproducible_with_the_seed(tmp_path, fmu_dir):
    text = "version: 1\nseed: {}\nevents:\n  - {{time: 0, noise: Controller.psi, value: 3.0}}\n"
    runs = [run_system("medusa_fourier", stop_time=20.0, fmu_dir=fmu_dir,
                       scenario=scenario_file(tmp_path, text.format(seed), f"s{k}.yaml")).rows
            for k, seed in enumerate((3, 3, 4))]
    assert np.array_equal(runs[0], runs[1]) and not np.array_equal(runs[0], runs[2])


def test_events_appear_in_the_results(tmp_path, fmu_dir, capsys):
    scenario = scenario_file(tmp_path, '{"version": 1, "events": [{"time": 2.5, "set": "Plant.fault_time", "value": 0}]}',
                             "scenario.json")
    output = tmp_path / "run.csv"
    assert main(["run", "medusa_fourier", "--fmus", str(fmu_dir), "--stop-time", "5", "--scenario", str(scenario),
                 "--output", str(output), "--json"]) == 0
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert result["events"] == [{"time": 2.5, "component": "Plant", "variable": "fault_time", "action": "set",
                                 "value": 0.0}]
    with open(output.with_suffix(".events.csv")) as f:
        assert list(csv.DictReader(f)) == [{"time": "2.5", "component": "Plant", "variable": "fault_time",
                                            "action": "set", "value": "0.0"}]
    assert main(["run", "medusa_fourier", "--fmus", str(fmu_dir), "--stop-time", "5", "--scenario", str(scenario)]) == 0
    assert "event at t = 2.5 s: set Plant.fault_time = 0" in capsys.readouterr().out


@pytest.mark.parametrize("text, message", [
    ("version: 1\nevents:\n  - {time: 1, set: Plnat.x0, value: 1}\n", "line 3: set Plnat.x0: unknown component 'Plnat'"),
    ("version: 1\nevents:\n  - {time: 1, set: Plant.heading, value: 1}\n", "line 3: set Plant.heading: component Plant has no variable 'heading'"),
    ("version: 1\nevents:\n\n  - {time: 1, set: Plant.K, value: 1}\n", "line 4: set Plant.K: K is a fixed parameter, it cannot change"),
    ("version: 1\nevents:\n  - {time: 9000, set: Plant.fault_time, value: 1}\n", "line 3: set Plant.fault_time: time 9000.0 is outside the run [0.0, 1600.0]"),
    ("version: 1\nevents:\n  - {time: 1, set: Plant.fault_time, value: abc}\n", "line 3: Plant.fault_time value = 'abc' is not a finite number"),
    ("version: 1\nevents:\n  - {time: 1, bias: Plant.x, value: 1}\n", "line 3: bias Plant.x: x is a output; bias applies to inputs"),
    ("version: 1\nevents:\n  - {time: 1, set: Plant.failed_thruster, value: 1.5}\n",
     "line 3: set Plant.failed_thruster: parameter failed_thruster = 1.5 is not a 32-bit integer"),
    ("version: 1\nevents:\n  - {time: 1, set: Plant.failed_thruster, value: 4294967298}\n",
     "line 3: set Plant.failed_thruster: parameter failed_thruster = 4294967298.0 is not a 32-bit integer"),
    ("version: 1\nevents:\n  - {time: 1, set: Plant.failed_thruster, value: 7}\n", "is outside [0, 2]"),
    ("version: 1\nevents:\n  - {time: 1, set: Plant.a_port, value: 7}\n",
     "line 3: set Plant.a_port: a_port is connected, and the connection would overwrite"),
    ("version: 1\nevents:\n  - {time: 1, bias: Plant.current_x, value: 1}\n", "line 3: bias Plant.current_x: current_x is not connected"),
    ("version: 1\nevents:\n  - {time: 1, explode: Plant.x}\n", "line 3: an event has exactly one of set, override, bias, noise, release"),
    ("version: 2\nevents: []\n", "line 1: version must be 1"),
    ("version: 1\nevents: [\n", "not YAML or JSON"),
    ("version: 1\nlinks:\n  Controller: {drop: 2}\n", "line 3: drop = 2 is outside [0.0, 1.0]"),
    ("version: true\nevents: []\n", "line 1: version must be 1, got True"),
    ("version: 1\nevents:\n  - {time: 1, time: 2, set: Plant.fault_time, value: 1}\n",
     "line 3: key 'time' given twice (first on line 3)"),
    ("version: 1\nseed: 1\nevents: []\nseed: 2\n", "line 4: key 'seed' given twice (first on line 2)"),
    ("version: 1\nevents:\n  - !!python/object/apply:os.system [true]\n",
     "line 3: could not determine a constructor for the tag"),
])
def test_bad_scenario_is_refused_before_the_run_naming_the_line(tmp_path, fmu_dir, capsys, text, message):
    scenario = scenario_file(tmp_path, text)
    output = tmp_path / "never.csv"
    assert main(["run", "medusa_fourier", "--fmus", str(fmu_dir), "--scenario", str(scenario),
                 "--output", str(output)]) == 2
    error = capsys.readouterr().err
    assert f"scenario {scenario}" in error and message in error
    assert not output.exists()  # refused before anything ran


@pytest.mark.parametrize("kind", ["FIFO", "/dev/zero", "folder", "too large"])
def test_a_scenario_that_is_no_bounded_regular_file_is_refused_at_once(tmp_path, fmu_dir, capsys, kind):
    """Nothing is read from a FIFO (it would block for ever) nor from a device (it never ends)."""
    path = {"FIFO": tmp_path / "fifo.yaml", "/dev/zero": Path("/dev/zero"), "folder": tmp_path,
            "too large": tmp_path / "big.yaml"}[kind]
    if kind == "FIFO":
        os.mkfifo(path)
    if kind == "too large":
        with open(path, "wb") as f:
            f.truncate(MAX_BYTES + 1)
    assert main(["run", "medusa_fourier", "--fmus", str(fmu_dir), "--scenario", str(path)]) == 2
    error = capsys.readouterr().err
    expected = {"FIFO": "not a regular file (a FIFO)", "/dev/zero": "not a regular file (a character device)",
                "folder": "not a regular file (a folder)", "too large": "8388609 bytes, more than the 8 MiB a scenario may have"}
    assert f"scenario {path}: {expected[kind]}" in error, error


def test_events_are_applied_in_time_linear_in_their_number(tmp_path, fmu_dir):
    """100 000 events on one input, each looked at once: the pending events of a component are a
    queue in time order, not scanned at every step."""
    from seacosim.orchestration.scenario import ScenarioRun, load_scenario

    lines = ["version: 1", "events:"] + [f"  - {{time: {k * 0.01:.2f}, override: Controller.x, value: {k}}}"
                                          for k in range(100_000)]
    scenario = load_scenario(scenario_file(tmp_path, "\n".join(lines) + "\n"))
    events = ScenarioRun(scenario)
    looked = []
    pending = events.pending["Controller"]
    for step in range(1001):
        before = len(pending)
        names, values = events.values_for("Controller", step * 1.0, ["x"], [0.0])
        looked.append(before - len(pending))
        assert values == [min(100 * step, 99_999)]
    assert sum(looked) == 100_000 and len(events.log) == 100_000
