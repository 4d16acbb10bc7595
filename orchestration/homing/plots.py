"""Figures a person can look at: trajectories, thruster commands and distance to the recovery point."""

import numpy as np

from seacosim.orchestration.figures import (event_key, event_times, mark_events, mark_events_on_track, plt, save,
                                            track_panel)

SIDES = (("portside", "a_port", "port_working", "-"), ("starboard", "a_starboard", "starboard_working", "--"))
NOTE_CHARS = 60  # a command axis' label and notes in one line at most, beside each other
# a HIL run's link states, from its columns: the commands the plant got were not the controller's
LINK_STATES = (("failsafe", "tab:red", "red", "link in fail-safe"), ("held", "tab:orange", "orange", "last command held"))


def plot_homing(runs, path, x_r=0.0, y_r=0.0, R_f=5.0, events=()):
    """The PNG (or PDF, SVG) of `homing_figure`."""
    save(homing_figure(runs, x_r, y_r, R_f, events), path)


def homing_figure(runs, x_r=0.0, y_r=0.0, R_f=5.0, events=()):
    """Trajectories, commands and distances of runs, {label: dict of 1-D arrays time, x, y,
    a_port, a_starboard (the commands sent), port_working, starboard_working (1 while that
    thruster gives thrust, 0 once it has failed)}: one command axis per run, sharing x and y.
    events: the scenario events applied (dicts of time, component, variable, action, value),
    marked on every panel."""
    n = len(runs)
    fig = plt.figure(figsize=(12, max(7.0, 3.0 + 1.6 * n)), layout="constrained")
    grid = fig.add_gridspec(n + 1, 2, width_ratios=(1.1, 1), height_ratios=[1] * n + [max(1.0, n / 2)])
    ax_xy = fig.add_subplot(grid[:, 0])
    ax_d = fig.add_subplot(grid[n, 1])
    command_axes = []
    for k in range(n):
        command_axes.append(fig.add_subplot(grid[k, 1], sharex=ax_d, sharey=command_axes[0] if k else None))
    times = event_times(events)
    for (label, run), ax_a in zip(runs.items(), command_axes):
        (line,) = ax_xy.plot(run["x"], run["y"], lw=0.9, label=label)
        ax_xy.plot(run["x"][0], run["y"][0], "o", color=line.get_color())
        mark_events_on_track(ax_xy, times, run["time"], run["x"], run["y"])
        _commands(ax_a, run, label, line.get_color())
        ax_d.plot(run["time"], np.hypot(run["x"] - x_r, run["y"] - y_r), lw=0.9, color=line.get_color(), label=label)
    ax_xy.add_patch(plt.Circle((x_r, y_r), R_f, fill=False, ls="--", color="k", lw=0.8))
    ax_xy.plot(x_r, y_r, "k+", ms=12, mew=1.5, zorder=5)
    track_panel(ax_xy, [run["x"] for run in runs.values()] + [[x_r - R_f, x_r + R_f]],
                [run["y"] for run in runs.values()] + [[y_r - R_f, y_r + R_f]])
    ax_xy.set(xlabel="x (m)", ylabel="y (m)", title="Trajectories (o: start, +: recovery point, dashed: R_f)")
    ax_xy.legend(loc="best", fontsize=8)
    for ax_a in command_axes:
        ax_a.tick_params(labelbottom=False)
    ax_d.axhline(R_f, ls="--", color="k", lw=0.8)
    ax_d.annotate(f"R_f = {R_f:g} m", (0, R_f), xycoords=ax_d.get_yaxis_transform(), xytext=(3, 3),
                  textcoords="offset points", ha="left", va="bottom", fontsize=8)
    ax_d.set(xlabel="time (s)", ylabel="distance to X_r (m)", title="Distance to the recovery point")
    ax_d.set_yscale("log")
    mark_events(command_axes + [ax_d], times)
    event_key(fig, times)
    return fig


def _commands(ax, run, label, color):
    """The commands a run sends, on its own axis: only the thrusters it commands (both if it
    commands none), each named in the y label; a commanded thruster's time failed shaded, and
    a HIL run's steps in fail-safe or holding its last command (its optional 0/1 arrays
    failsafe and held)."""
    t = run["time"]
    sent = [side for side in SIDES if np.any(run[side[1]] != 0)] or list(SIDES)
    for name, a, working, ls in sent:
        ax.plot(t, run[a], lw=0.7, ls=ls, color=color)
        failed = _failed(run, working)
        if failed.any():
            _shade(ax, t, failed, color="0.88")
    ax.set_ylabel(f"{sent[0][0]}\ncommand (%)" if len(sent) == 1 else
                  f"{sent[0][0]} (solid),\n{sent[1][0]} (dashed) (%)", fontsize=8)
    ax.set_title(label, loc="left", fontsize=9, color=color)
    notes = _failures(run, {name for name, *_ in sent})
    for key, colour, colour_name, what in LINK_STATES:
        steps = np.asarray(run.get(key, ())) != 0
        if steps.any():
            _shade(ax, t, steps, color=colour, alpha=0.2)
            notes.append(f"{what} {np.count_nonzero(steps)} steps ({colour_name})")
    one_line = "; ".join(notes)  # beside the label, or a note a line, upwards, where that would reach it
    ax.set_title(one_line if len(label) + len(one_line) < NOTE_CHARS else "\n".join(notes), loc="right", fontsize=8)


def _shade(ax, t, samples, **style):
    """The full height of an axis over the steps that start at the samples flagged."""
    ax.fill_between(t, 0, 1, where=samples | np.r_[False, samples[:-1]], transform=ax.get_xaxis_transform(), lw=0,
                    **style)


def _failed(run, working):
    """Per sample, whether the thruster of the 0/1 array (or constant) `working` has failed."""
    return np.broadcast_to(run[working], run["time"].shape) == 0


def _failures(run, sent):
    """'starboard failed from t = 0 s' for each thruster that fails during the run (shaded: a
    commanded one)."""
    t = run["time"]
    notes = []
    for name, _, working, _ in SIDES:
        failed = _failed(run, working)
        if failed.any():
            first, end = t[np.argmax(failed)], t[min(len(t) - np.argmax(failed[::-1]), len(t) - 1)]
            when = f"from t = {first:g} s" if failed[-1] else f"t = {first:g} to {end:g} s"
            notes.append(f"{name} failed {when}" + (" (shaded)" if name in sent else ""))
    return notes
