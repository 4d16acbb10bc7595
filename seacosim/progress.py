"""Progress on stderr for the waits a user would otherwise sit through in silence: a tqdm bar
(`bar`), a line saying what is running (`say`), or, before a compile, one line saying what
compiles and about how long that took on this machine the last time (`compiling`).

Shown only when stderr is a terminal and the command was not asked for --json (`quiet`): a log
or a pipe gets none of it, and stdout (a JSON result, a CSV) never does.
"""

import json
import os
import sys
import threading
import time
from contextlib import contextmanager
from pathlib import Path

_QUIET = {"on": False}
RECORDS = "compile_times.json"  # in the folder `compiling` is given: {what: seconds the last compile took}


def quiet(on=True):
    """No progress from now on, whatever stderr is (--json)."""
    _QUIET["on"] = on


def shown():
    """Whether progress is shown: stderr is a terminal and `quiet` was not asked for."""
    isatty = getattr(sys.stderr, "isatty", None)
    return not _QUIET["on"] and isatty is not None and isatty()


def say(line):
    """One line on stderr, when progress is shown, above any bar drawn."""
    if shown():
        from tqdm import tqdm

        tqdm.write(f"seacosim: {line}", file=sys.stderr)


def bar(iterable=None, *, show=True, **options):
    """A tqdm bar on stderr, disabled when progress is not shown (or not `show`: a caller's
    inner loop); tqdm's own options."""
    from tqdm import tqdm

    return tqdm(iterable, file=sys.stderr, disable=not (show and shown()), mininterval=0.5, dynamic_ncols=True,
                leave=False, **options)


@contextmanager
def compiling(what, typical_s, records):
    """Say, before the wait, that `what` compiles and about how long: what its compiles took on
    this machine the last time (kept in the folder `records`), else `typical_s` (None: not
    known); once per process, its later compiles counted with the first. A compile inside
    another (numba typing the functions a kernel calls) is part of that one."""
    if _COMPILING:
        yield
        return
    path = Path(records) / RECORDS
    try:
        seen = json.loads(path.read_text())
        seen = seen if isinstance(seen, dict) else {}
    except (OSError, ValueError):  # none yet, or unreadable: only the estimate is lost
        seen = {}
    last = seen.get(what)
    if what not in _SPENT:
        about = (f"about {_rounded(last)} on this machine" if isinstance(last, (int, float)) else
                 f"typically about {_rounded(typical_s)}" if typical_s else "once")
        say(f"compiling {what} ({about}; later runs reuse it) ...")
    start = time.monotonic()
    _COMPILING.append(what)
    try:
        with _ticking(last if isinstance(last, (int, float)) else typical_s):
            yield
    finally:
        _COMPILING.pop()
    _SPENT[what] = _SPENT.get(what, 0.0) + time.monotonic() - start
    seen[what] = round(_SPENT[what], 1)
    try:
        staged = path.with_suffix(f".{os.getpid()}.tmp")
        staged.write_text(json.dumps(seen, indent=1, sort_keys=True))
        os.replace(staged, path)  # whole, even with two processes racing
    except OSError:
        pass


_COMPILING = []  # the compile under way, if any
_SPENT = {}  # what: seconds its compiles took in this process


@contextmanager
def _ticking(expected_s):
    """While a compile runs, its seconds so far redrawn each second, against `expected_s` where
    known: a long compile is never silent."""
    if not shown():
        yield
        return
    # the estimate as text, not tqdm's total, which tqdm drops once the count passes it
    ticks = bar(bar_format="  {n:.0f} s" + (f" of about {expected_s:.0f} s" if expected_s else ""))
    done = threading.Event()

    def tick():
        while not done.wait(1.0):
            ticks.update(1)

    thread = threading.Thread(target=tick, daemon=True)
    thread.start()
    try:
        yield
    finally:
        done.set()
        thread.join()
        ticks.close()


def _rounded(seconds):
    return f"{max(seconds, 1):.0f} s" if seconds < 90 else f"{seconds / 60:.0f} min"


__all__ = ["bar", "compiling", "quiet", "say", "shown"]
