"""Ctrl-C, SIGTERM and SIGHUP as exceptions raised where a run can stop cleanly.

The FMUs' Python slaves run in the master's own interpreter: a KeyboardInterrupt raised inside
one of their calls would be caught there and reported as an FMU error. Within `deferred()` a
signal is held, and `check()` (the master calls it between steps) raises it; elsewhere it is
raised at once, as Python does by default.
"""

import signal
import threading
from contextlib import contextmanager


class Terminated(KeyboardInterrupt):
    """SIGTERM (or SIGHUP: the terminal closed), handled as Ctrl-C is: the run stops and what it
    wrote is kept."""


_state = {"depth": 0, "pending": None, "received": None}


def _handler(signum, frame):
    interrupt = Terminated if signum in (signal.SIGTERM, signal.SIGHUP) else KeyboardInterrupt
    _state["received"] = interrupt
    if _state["depth"]:
        _state["pending"] = interrupt
        return
    raise interrupt()


def check():
    """Raise the signal held since the last check, if any."""
    pending, _state["pending"] = _state["pending"], None
    if pending is not None:
        raise pending()


@contextmanager
def deferred():
    _state["depth"] += 1
    try:
        yield
    finally:
        _state["depth"] -= 1
    check()


@contextmanager
def handled():
    """SIGINT, SIGTERM and SIGHUP through `_handler` for the block (main thread only; elsewhere a
    no-op)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {sig: signal.signal(sig, _handler) for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def behind(error):
    """The KeyboardInterrupt (or Terminated) an exception stands for, through its causes and
    contexts (numba wraps one in a SystemError, numpy's import in an ImportError), or the one a
    signal raised through `handled()` where a library lost it (numpy's C import turns it into an
    ImportError that names another module); else None."""
    received = _state["received"]
    while error is not None:
        if isinstance(error, KeyboardInterrupt):
            return error
        error = error.__cause__ or error.__context__
    return received() if received is not None else None
