"""What the operating system offers a real-time process, asked for and reported: a fixed
real-time priority (SCHED_FIFO), CPU affinity and memory locked in RAM (mlockall). `hil` and
`serve` ask on request (--rt-priority, --cpus, --lock-memory); each is optional and each is
reported as granted or refused with the OS's reason, never an error: a run on a machine that
grants nothing runs as before, and its report says so.

Why: a busy machine's scheduler gives a normal process its turn within its time slice (several
ms), so a paced step can start that late; a SCHED_FIFO thread runs as soon as it is ready, ahead
of every normal one. Linux caps real-time threads at 95 % of each second
(/proc/sys/kernel/sched_rt_runtime_us), so the pacer's spin cannot lock the machine up.
"""

import ctypes
import ctypes.util
import os

MAX_PRIORITY = 99  # SCHED_FIFO priorities are 1 .. 99 on Linux
MCL_CURRENT, MCL_FUTURE = 1, 2


def parse_cpus(text):
    """{0, 2, 3} of '0,2-3'; ValueError naming what is wrong."""
    cpus = set()
    for part in text.split(","):
        first, sep, last = part.strip().partition("-")
        if not first.isdigit() or (sep and not last.isdigit()):
            raise ValueError(f"--cpus {text!r}: expected CPU numbers and ranges such as 0,2-3")
        cpus.update(range(int(first), int(last if sep else first) + 1))
    if not cpus:
        raise ValueError(f"--cpus {text!r}: no CPU named")
    return cpus


def check(priority=None, cpus=None):
    """ValueError for a priority outside 1 .. 99 or a bad CPU list, before any work."""
    if priority is not None and (isinstance(priority, bool) or not 1 <= priority <= MAX_PRIORITY):
        raise ValueError(f"--rt-priority must be 1 .. {MAX_PRIORITY} (SCHED_FIFO), got {priority}")
    return parse_cpus(cpus) if cpus is not None else None


def claim(priority=None, cpus=None, lock_memory=False):
    """Ask for each thing requested; returns {what: {"requested": ..., "granted": bool, "reason": ...}}
    for the run's report (empty when nothing was asked). `cpus` is check()'s set."""
    report = {}
    if priority is not None:
        report["scheduler"] = _granted(f"SCHED_FIFO priority {priority}", _fifo, priority)
    if cpus is not None:
        report["affinity"] = _granted(f"CPUs {sorted(cpus)}", os.sched_setaffinity, 0, cpus)
    if lock_memory:
        report["memory_locked"] = _granted("mlockall(MCL_CURRENT | MCL_FUTURE)", _lock_memory)
    return report


def _granted(requested, ask, *args):
    try:
        ask(*args)
    except (OSError, AttributeError, ValueError) as error:  # AttributeError: not Linux
        return {"requested": requested, "granted": False, "reason": str(error)}
    return {"requested": requested, "granted": True}


def _fifo(priority):
    os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))


def _lock_memory():
    libc = ctypes.CDLL(ctypes.util.find_library("c"), use_errno=True)
    if libc.mlockall(MCL_CURRENT | MCL_FUTURE) != 0:
        errno = ctypes.get_errno()
        raise OSError(errno, os.strerror(errno))


def summary(report):
    """One line: what was granted and what was refused (and why)."""
    return "; ".join(f"{what} {entry['requested']}: " + ("granted" if entry["granted"] else f"refused ({entry['reason']})")
                     for what, entry in report.items())
