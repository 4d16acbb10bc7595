"""Figures a person can look at: trajectories, thruster commands and distance to the recovery point."""

import matplotlib

matplotlib.use("Agg")  # files only; no screen is assumed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def plot_homing(runs, path, x_r=0.0, y_r=0.0, R_f=5.0):
    """runs: {label: dict of 1-D arrays with keys time, x, y, a (the working thruster's command)}."""
    fig = plt.figure(figsize=(12, 7), layout="constrained")
    grid = fig.add_gridspec(2, 2, width_ratios=(1.1, 1))
    ax_xy = fig.add_subplot(grid[:, 0])
    ax_a = fig.add_subplot(grid[0, 1])
    ax_d = fig.add_subplot(grid[1, 1], sharex=ax_a)
    for label, run in runs.items():
        (line,) = ax_xy.plot(run["x"], run["y"], lw=0.9, label=label)
        ax_xy.plot(run["x"][0], run["y"][0], "o", color=line.get_color())
        ax_a.plot(run["time"], run["a"], lw=0.6, color=line.get_color(), label=label)
        ax_d.plot(run["time"], np.hypot(run["x"] - x_r, run["y"] - y_r), lw=0.9, color=line.get_color(), label=label)
    ax_xy.add_patch(plt.Circle((x_r, y_r), R_f, fill=False, ls="--", color="k", lw=0.8))
    ax_xy.plot(x_r, y_r, "k+", ms=10)
    ax_xy.set(xlabel="x (m)", ylabel="y (m)", title="Trajectories (o: start, +: recovery point, dashed: R_f)", aspect="equal")
    ax_xy.legend(loc="best", fontsize=8)
    ax_a.set(ylabel="thruster command a (%)", title="Command of the working thruster")
    ax_d.axhline(R_f, ls="--", color="k", lw=0.8)
    ax_d.set(xlabel="time (s)", ylabel="distance to X_r (m)", title="Distance to the recovery point")
    ax_d.set_yscale("log")
    fig.savefig(path, dpi=120)
    plt.close(fig)
