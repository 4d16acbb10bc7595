"""What the master tells at each completed communication point (libcosim's observers): each
observer's `start(columns)` once the instances exist, `step(t, row)` at every point, in the
order given, and `close()` at the end, also after a failure. A row is refused (RunError) by
`FiniteValues` before any later observer records it, so no result reads as a number it is not;
`HeldErrors` says the errors an FMU logged in a call it did not refuse, `RowSpool` keeps the
rows, `ResultCsv` writes them as they come, `SimulatedTime` shows how far the run has come on a
terminal."""

import csv
import fcntl
import io
import math
import tempfile
import time
from array import array

import numpy as np

from seacosim import progress
from seacosim.orchestration.instance import RunError, echo_errors, taken_errors

FLUSH_SECONDS = 1.0  # a result CSV is on disk at most this much wall time behind the run
FLUSH_CHARACTERS = 1 << 16  # and holds at most this much text: memory bounded however fast the run


class FiniteValues:
    """Stops the run at the first output that is NaN or infinite, naming the FMU and its log."""

    def __init__(self, instances):
        self.instances = instances

    def start(self, columns):
        self.columns = columns

    def step(self, t, row):
        if math.isfinite(sum(row)):  # NaN or inf in any makes the sum so (and finite values may overflow it)
            return
        bad = next(((c, v) for c, v in zip(self.columns[1:], row[1:]) if not math.isfinite(v)), None)
        if bad is not None:
            column, value = bad
            component = column.partition(".")[0]
            raise RunError(component, t, 3, taken_errors(self.instances[component]) + [f"output {column} is {value}"])

    def close(self):
        pass


class SimulatedTime:
    """A progress bar over the run's simulated time, on a terminal only (`progress.bar`)."""

    def __init__(self, name, start, stop):
        self.name, self.begin, self.length = name, start, stop - start
        self.bar = None  # from the start: the instances may fail before it

    def start(self, columns):
        self.bar = progress.bar(total=self.length, desc=f"co-simulating {self.name}",
                                bar_format="{desc}: {percentage:3.0f}%|{bar}| t = {n:.1f} of {total:g} s simulated "
                                           "[{elapsed}<{remaining}]")

    def step(self, t, row):
        self.bar.update(t - self.begin - self.bar.n)

    def close(self):
        if self.bar is not None:
            self.bar.close()


class HeldErrors:
    """The errors the instances hold that no RunError took (their call went on), on stderr at
    the end of the step they came in."""

    def __init__(self, instances):
        self.instances = instances

    def start(self, columns):
        pass

    def step(self, t, row):
        for instance in self.instances.values():
            if instance.held_errors:
                echo_errors(instance)

    def close(self):
        pass


class RowSpool:
    """The run's rows, spooled as float64 to an unnamed temporary file and mapped back read-only
    when the run ends: the process's memory stays flat however long the run, since the OS pages
    the map in only as it is read (and out again under pressure)."""

    def __init__(self):
        self.file = tempfile.TemporaryFile()
        self.width, self.count = 0, 0

    def start(self, columns):
        self.width = len(columns)

    def step(self, t, row):
        self.file.write(array("d", row))
        self.count += 1

    def array(self):
        """The rows as an (n, width) array; a file-backed map, not a copy."""
        if not self.count:
            return np.empty((0, self.width))
        self.file.flush()
        return np.memmap(self.file, dtype=float, mode="r", shape=(self.count, self.width))

    def close(self):
        self.file.close()  # a map handed out keeps its own reference to the data


class ResultCsv:
    """The rows into a CSV in the FMI cross-check format (time first, quoted names), in whole
    rows (`ResultFile`), so a run that fails midway leaves its results up to the failure."""

    def __init__(self, path):
        self.file = ResultFile(path)
        self.writer = csv.writer(self.file.pending, quoting=csv.QUOTE_NONNUMERIC)

    def start(self, columns):
        self.writer.writerow(columns)

    def step(self, t, row):
        self.writer.writerow(row)
        self.file.flush_if_due()

    def close(self):
        self.file.close()


class ResultFile:
    """A result CSV written in whole rows: rows collect in `pending` and go to disk in one write
    at least every FLUSH_SECONDS of wall time or FLUSH_CHARACTERS of text, whichever comes first,
    and when the file is closed (also on an exception, Ctrl-C or SIGTERM), so the file always
    ends on a complete row."""

    def __init__(self, path):
        self.path = path
        try:
            self.file = open(path, "ab", buffering=0)  # truncated once it is ours (the lock)
        except OSError as error:
            raise OSError(f"result file {path}: {error.strerror or error}") from None
        try:  # two runs into one file would interleave their rows
            fcntl.flock(self.file, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self.file.close()
            raise OSError(f"result file {path}: another run is writing it") from None
        self.file.truncate(0)
        self.pending = io.StringIO(newline="")
        self.last = time.monotonic()

    def flush_if_due(self):
        if self.pending.tell() >= FLUSH_CHARACTERS or time.monotonic() - self.last >= FLUSH_SECONDS:
            self.flush()

    def flush(self):
        text = self.pending.getvalue()
        if text:
            try:
                self.file.write(text.encode())
            except OSError as error:  # a full disk, a device that refuses writes
                raise OSError(f"result file {self.path}: {error.strerror or error}") from None
            self.pending.seek(0)
            self.pending.truncate()
        self.last = time.monotonic()

    def close(self):
        try:
            self.flush()
        finally:
            self.file.close()


