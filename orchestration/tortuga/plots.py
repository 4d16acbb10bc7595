"""The figure of a Tortuga run: track, thruster angles, speed along the demanded course."""

import numpy as np

from seacosim.orchestration.figures import event_key, event_times, mark_events, mark_events_on_track, plt, save, \
    track_panel


def plot_tortuga(run, path, name, events=()):
    """The PNG (or PDF, SVG) of `tortuga_figure`."""
    save(tortuga_figure(run, name, events), path, dpi=110)


def tortuga_figure(run, name, events=()):
    """Track, thruster angles and speed of a run, a dict of 1-D arrays time, x, y, along (the
    speed along beta_d) and the (n, 4) angles alpha (rad). events: the scenario events applied,
    marked on every panel."""
    t = run["time"]
    fig, (track, angles, speed) = plt.subplots(1, 3, figsize=(15, 4.8), layout="constrained")
    times = event_times(events)
    track.plot(run["x"], run["y"])
    track.plot(run["x"][0], run["y"][0], "o", color="C0")
    mark_events_on_track(track, times, t, run["x"], run["y"])
    track_panel(track, [run["x"]], [run["y"]])
    track.set(xlabel="x (m)", ylabel="y (m)", title=f"{name}: track (o: start)")
    for k, group in enumerate(_equal_columns(run["alpha"])):  # thinner and thinner: one over another shows
        angles.plot(t, np.degrees(run["alpha"][:, group[0]]), lw=2.6 - 0.5 * k,
                    label=", ".join(f"alpha_{i + 1}" for i in group))
    angles.set(xlabel="time (s)", ylabel="thruster angle (deg)", title="thruster angles")
    angles.legend(fontsize=8)
    speed.plot(t, run["along"])
    speed.set(xlabel="time (s)", ylabel="speed along beta_d (m/s)", title="speed along the demanded course")
    mark_events([angles, speed], times)
    event_key(fig, times)
    return fig


def _equal_columns(alpha):
    """The indices of the angles, those equal over the whole run together (a symmetric layout
    has pairs): one line each, which would hide each other."""
    groups = []
    for i in range(alpha.shape[1]):
        group = next((g for g in groups if np.allclose(alpha[:, g[0]], alpha[:, i], rtol=0, atol=1e-9)), None)
        groups.append([i]) if group is None else group.append(i)
    return groups
