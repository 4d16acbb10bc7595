"""What the figures show, read from the figure objects (not pixels): track panels at equal aspect
that hold the track with padding, one command axis per homing law naming the thruster
commanded, a mark at every scenario event time on every panel; and that each PNG is written."""

import csv

import numpy as np
import pytest

from seacosim.orchestration.cosim import run_system
from seacosim.orchestration.figures import MIN_RATIO, PAD, plt, track_panel
from seacosim.orchestration.homing import plots as homing_plots
from seacosim.orchestration.homing.closed_loop import HomingSetup
from seacosim.orchestration.homing.demo import homing_table
from seacosim.orchestration.homing.plots import homing_figure
from seacosim.orchestration.homing.results import evaluate
from seacosim.orchestration.homing.sweep import _coincident, write_sweep
from seacosim.orchestration.tortuga.plots import tortuga_figure

T = np.linspace(0.0, 600.0, 6001)
EVENTS = [{"time": 300.0, "component": "Plant", "variable": "failed_thruster", "action": "set", "value": 2.0},
          {"time": 100.0, "component": "Plant", "variable": "current_y", "action": "set", "value": -0.03},
          {"time": 300.0, "component": "Controller", "variable": "x", "action": "bias", "value": 2.0},
          {"time": 450.0, "component": "Controller", "variable": "x", "action": "release", "value": None}]


def homing_run(port=True, port_failed_at=None):
    """A run that commands one thruster; the other failed from t = 0, or the commanded one from
    port_failed_at."""
    a = 30.0 + 30.0 * np.sin(T / 20.0)
    working = np.ones_like(T) if port_failed_at is None else (T < port_failed_at).astype(float)
    return {"time": T, "x": 70.0 - T / 10.0, "y": 70.0 - T / 10.0, "a_port": a if port else 0 * T,
            "a_starboard": 0 * T if port else a, "port_working": working if port else np.zeros_like(T),
            "starboard_working": np.zeros_like(T) if port else np.ones_like(T)}


def drawn(fig):
    fig.canvas.draw()  # aspect and layout are applied when drawn
    return fig


def event_lines(ax):
    """x of the vertical event marks of an axis (its LineCollections)."""
    return sorted(segment[0][0] for collection in ax.collections if hasattr(collection, "get_segments")
                  for segment in collection.get_segments())


def overlap(a, b):
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def test_a_straight_track_is_a_readable_panel_at_equal_aspect():
    x, y = np.linspace(0.0, 113.0, 600), np.zeros(600)
    fig = tortuga_figure({"time": np.linspace(0, 60, 600), "x": x, "y": y, "along": np.ones(600),
                          "alpha": np.tile(np.radians([45.0, -45.0, 45.0, -45.0]), (600, 1))}, "straight")
    track = drawn(fig).axes[0]
    (x0, x1), (y0, y1) = track.get_xlim(), track.get_ylim()
    assert track.get_aspect() == 1.0
    assert x0 <= -PAD * 113.0 + 1e-9 and x1 >= 113.0 * (1 + PAD) - 1e-9  # the track and its padding
    assert y1 - y0 >= MIN_RATIO * (x1 - x0) and y0 < 0.0 < y1  # a panel, not a line
    renderer = fig.canvas.get_renderer()
    for ticks in (track.get_xticklabels(), track.get_yticklabels()):
        boxes = [t.get_window_extent(renderer) for t in ticks if t.get_text()]
        assert len(boxes) >= 3 and not any(overlap(a, b) for a, b in zip(boxes, boxes[1:]))
    assert not overlap(track.title.get_window_extent(renderer), track.get_window_extent(renderer))
    # two pairs of equal angles: one line each, named by both
    assert [line.get_label() for line in fig.axes[1].get_lines()] == ["alpha_1, alpha_3", "alpha_2, alpha_4"]
    plt.close(fig)


def test_track_panel_holds_every_track_and_a_vehicle_that_stands_still():
    fig, ax = plt.subplots()
    track_panel(ax, [[0.0, 0.0]], [[5.0, 5.0]])
    drawn(fig)
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    assert x0 < 0.0 < x1 and y0 < 5.0 < y1 and min(x1 - x0, y1 - y0) >= 1.0
    plt.close(fig)


def test_one_command_axis_per_law_named_by_the_thruster_it_commands():
    runs = {"switching": homing_run(), "Fourier 0.05": homing_run(), "starboard law": homing_run(port=False)}
    fig = homing_figure(runs)
    command_axes = [ax for ax in fig.axes if ax.get_title(loc="left")]
    assert [ax.get_title(loc="left") for ax in command_axes] == list(runs)
    assert [len(ax.get_lines()) for ax in command_axes] == [1, 1, 1]  # one curve per law, each on its own axis
    assert [ax.get_ylabel() for ax in command_axes] == ["portside\ncommand (%)"] * 2 + ["starboard\ncommand (%)"]
    assert [ax.get_title(loc="right") for ax in command_axes] == ["starboard failed from t = 0 s"] * 2 + \
        ["portside failed from t = 0 s"]
    shared = command_axes[0].get_shared_x_axes()
    assert all(shared.joined(command_axes[0], ax) for ax in command_axes[1:])
    plt.close(fig)


def test_a_commanded_thruster_that_fails_is_named_and_its_time_shaded():
    fig = homing_figure({"run": homing_run(port_failed_at=300.0)})
    (ax,) = [ax for ax in fig.axes if ax.get_title(loc="left")]
    assert ax.get_ylabel() == "portside\ncommand (%)"
    assert ax.get_title(loc="right") == "portside failed from t = 300 s (shaded)\nstarboard failed from t = 0 s"
    (shade,) = [c for c in ax.collections if not hasattr(c, "get_segments")]
    xs = shade.get_paths()[0].vertices[:, 0]
    assert xs.min() == pytest.approx(300.0) and xs.max() == pytest.approx(600.0)
    plt.close(fig)


def test_a_hil_runs_link_states_are_shaded_and_counted():
    failsafe, held = ((T >= 80) & (T < 100)).astype(float), ((T >= 120) & (T < 121)).astype(float)
    fig = homing_figure({"hil": {**homing_run(), "failsafe": failsafe, "held": held}})
    (ax,) = [ax for ax in fig.axes if ax.get_title(loc="left")]
    assert ax.get_title(loc="right") == ("starboard failed from t = 0 s\nlink in fail-safe 200 steps (red)\n"
                                         "last command held 10 steps (orange)")
    renderer = drawn(fig).canvas.get_renderer()
    left, right = (next(c for c in ax.get_children() if getattr(c, "get_text", str)() == ax.get_title(loc=loc))
                   for loc in ("left", "right"))
    assert not overlap(left.get_window_extent(renderer), right.get_window_extent(renderer))
    spans = [c.get_paths()[0].vertices[:, 0] for c in ax.collections if not hasattr(c, "get_segments")]
    assert [(xs.min(), xs.max()) for xs in spans] == [pytest.approx((80.0, 100.0)), pytest.approx((120.0, 121.0))]
    plt.close(fig)


def test_every_time_panel_marks_each_event_time_and_the_key_says_what():
    fig = homing_figure({"run": homing_run()}, events=EVENTS)
    time_axes = [ax for ax in fig.axes if ax.get_xlabel() != "x (m)"]
    assert len(time_axes) == 2
    for ax in time_axes:
        assert event_lines(ax) == [100.0, 300.0, 450.0]  # events at one time share a line
        assert [t.get_text() for t in ax.texts if t.get_text() in "123"] == ["1", "2", "3"]
    track = next(ax for ax in fig.axes if ax.get_xlabel() == "x (m)")
    assert [t.get_text() for t in track.texts] == ["1", "2", "3"]  # where the vehicle was
    (key,) = fig.legends
    assert [t.get_text() for t in key.get_texts()] == [
        "1: t = 100 s, Plant.current_y = -0.03", "2: t = 300 s, Plant.failed_thruster = 2; Controller.x bias +2",
        "3: t = 450 s, Controller.x released"]
    plt.close(fig)
    run = {"time": T, "x": T, "y": 0 * T, "along": 0 * T, "alpha": np.zeros((len(T), 4))}
    fig = tortuga_figure(run, "tortuga", EVENTS)
    assert [event_lines(ax) for ax in fig.axes[1:3]] == [[100.0, 300.0, 450.0]] * 2
    plt.close(fig)


@pytest.fixture
def figures(monkeypatch):
    """The homing figures saved during a test, as they were saved."""
    saved, save = [], homing_plots.save
    monkeypatch.setattr(homing_plots, "save", lambda fig, path: (saved.append(fig), save(fig, path)))
    return saved


def test_a_scenario_run_plots_the_thruster_the_events_fail(tmp_path, fmu_dir, figures):
    scenario = tmp_path / "fail.yaml"
    scenario.write_text("version: 1\nevents:\n  - {time: 50, set: Plant.failed_thruster, value: 2}\n")
    png = tmp_path / "run.png"
    evaluate(run_system("medusa_fourier", stop_time=100.0, fmu_dir=fmu_dir, scenario=scenario), png)
    (ax,) = [ax for ax in figures[0].axes if ax.get_title(loc="left")]
    assert ax.get_ylabel() == "portside\ncommand (%)"  # the controller still commands the portside thruster
    assert ax.get_title(loc="right") == "portside failed from t = 50 s (shaded)\nstarboard failed t = 0 to 50 s"
    assert event_lines(ax) == [50.0]
    assert png.stat().st_size > 10_000


def test_the_demo_writes_homing_png_with_a_command_axis_per_law(tmp_path, figures):
    rows = homing_table(tmp_path, HomingSetup())  # the setup the batch engine has compiled for (its constants)
    command_axes = [ax for ax in figures[0].axes if ax.get_title(loc="left")]
    assert [ax.get_title(loc="left") for ax in command_axes] == [row["law"] for row in rows]
    assert {ax.get_ylabel() for ax in command_axes} == {"portside\ncommand (%)"}  # the paper's case: starboard failed
    assert (tmp_path / "homing.png").stat().st_size > 10_000


def test_the_sweep_writes_its_figures_with_one_label_per_point(tmp_path):
    rows = [{"lambda": lam, "J_ISE": 1.0, "J_E": 1.0, "J_ISE_std": ise, "J_E_std": e, "J_Tot_std": 0.8,
             "IF_ISE": 20.0, "IF_E": 15.0, "IF_Tot": 18.0} for lam, ise, e in
            ((0.05, 0.742, 0.908), (0.9, 0.868, 0.825), (0.95, 0.868, 0.825))]
    assert list(_coincident(rows).values()) == [[0.05], [0.9, 0.95]]  # Table B.8's equal rows share a label
    folder = write_sweep(rows, tmp_path)
    assert [row["lambda"] for row in csv.DictReader(open(folder / "lambda_sweep.csv"))] == ["0.05", "0.9", "0.95"]
    for name in ("pareto_front.png", "improvement_factors.png", "control_action.png"):
        assert (folder / name).stat().st_size > 10_000
