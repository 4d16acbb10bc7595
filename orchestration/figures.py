"""What every figure of the project shares: a file-only pyplot, track panels at equal aspect
that stay readable for a straight track, and the marks of a scenario's events."""

import matplotlib

matplotlib.use("Agg")  # files only; no screen is assumed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

PAD = 0.08  # of the larger span, around a track
MIN_SPAN = 1.0  # m: a track that stands still still gets a panel of this size
MIN_RATIO = 0.4  # the shorter span of a track panel, at least this fraction of the longer
LABELLED_TIMES = 20  # a scenario's first event times that get a number and a line in the key
EVENT_STYLE = {"color": "0.35", "ls": ":", "lw": 1.0}
NUMBER_STYLE = {"fontsize": 7, "color": "0.25", "bbox": {"boxstyle": "square,pad=0.1", "fc": "white", "ec": "none",
                                                         "alpha": 0.8}}  # an event's number, legible over a curve


def save(fig, path, dpi=120):
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def track_panel(ax, xs, ys):
    """Equal aspect, with limits holding every (x, y) track given plus PAD, and a span of at
    least MIN_RATIO of the other one's (a straight track along x shows as a panel, not a line);
    drawing widens one span to fill the panel's box."""
    x = np.concatenate([np.ravel(v) for v in xs])
    y = np.concatenate([np.ravel(v) for v in ys])
    centre = np.array([(x.min() + x.max()) / 2, (y.min() + y.max()) / 2])
    span = np.array([np.ptp(x), np.ptp(y)])
    span = np.maximum(span, max(MIN_RATIO * span.max(), MIN_SPAN)) + 2 * PAD * max(span.max(), MIN_SPAN)
    ax.update_datalim([centre - span / 2, centre + span / 2])  # limits set outright would be refused
    ax.margins(0)
    ax.autoscale_view()
    ax.set_aspect("equal", adjustable="datalim")  # the panel keeps its box; a span grows to fill it


def event_times(events):
    """[(time, 'what happened; ...')] of the events applied (dicts of time, component, variable,
    action, value), one entry per distinct time, in time order."""
    by_time = {}
    for event in sorted(events, key=lambda e: float(e["time"])):
        by_time.setdefault(float(event["time"]), []).append(_what(event))
    return [(t, "; ".join(what)) for t, what in by_time.items()]


def _what(event):
    name, action = f"{event['component']}.{event['variable']}", event["action"]
    if action == "release":
        return f"{name} released"
    value = float(event["value"])
    return {"set": f"{name} = {value:g}", "override": f"{name} held at {value:g}",
            "bias": f"{name} bias {value:+g}", "noise": f"{name} noise sd {value:g}"}[action]


def mark_events(axes, times):
    """A dotted vertical line at each event time on each time axis, the first LABELLED_TIMES
    numbered at its top."""
    if not times:
        return
    t = [time for time, _ in times]
    for ax in axes:
        ax.vlines(t, 0, 1, transform=ax.get_xaxis_transform(), zorder=1, **EVENT_STYLE)
        for k, time in enumerate(t[:LABELLED_TIMES], start=1):
            ax.annotate(str(k), (time, 1), xycoords=ax.get_xaxis_transform(), xytext=(2, -2),
                        textcoords="offset points", ha="left", va="top", **NUMBER_STYLE)


def mark_events_on_track(ax, times, t, x, y):
    """The vehicle's position at each numbered event time, on a track panel."""
    for k, (time, _) in enumerate(times[:LABELLED_TIMES], start=1):
        i = min(int(np.searchsorted(t, time - 1e-9)), len(t) - 1)
        ax.plot(x[i], y[i], "o", mfc="none", mec="0.25", ms=7, zorder=4)
        ax.annotate(str(k), (x[i], y[i]), xytext=(5, 5), textcoords="offset points", **NUMBER_STYLE)


def event_key(fig, times):
    """The key of the numbered events, under the panels."""
    if not times:
        return
    lines = [f"{k}: t = {time:g} s, {what}" for k, (time, what) in enumerate(times[:LABELLED_TIMES], start=1)]
    if len(times) > LABELLED_TIMES:
        lines.append(f"and {len(times) - LABELLED_TIMES} more event times (dotted lines)")
    fig.legend([plt.Line2D([], [], ls="none")] * len(lines), lines, loc="outside lower center",
               ncols=1 if len(lines) < 4 else 2, fontsize=8, handlelength=0, handletextpad=0,
               title="scenario events (dotted lines)", title_fontsize=8, frameon=False)
