"""Coefficient tables of the Fourier homing law in Table B.8's format (one row per lambda)."""

from pathlib import Path

import numpy as np

from seacosim.controllers.fourier_homing.model import N_COEFFICIENTS

TABLE_B8 = Path(__file__).with_name("table_b8.csv")
COLUMNS = ("lambda", "b0", "b1", "c1", "b2", "c2", "b3", "c3", "b4", "c4", "b5", "c5")
MAX_BYTES = 1 << 20  # a row is some 200 bytes: 5000 lambdas (a 3 GB file took 24 GB to parse)


def load_table(path=TABLE_B8):
    """{lambda: theta} from a CSV with the header of COLUMNS ('#' lines are comments)."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"coefficient table {path} is not a regular file" if path.exists() else
                         f"coefficient table not found: {path}")
    if path.stat().st_size > MAX_BYTES:
        raise ValueError(f"coefficient table {path}: {path.stat().st_size} bytes, more than the {MAX_BYTES} a "
                         "table may have (one row of some 200 bytes per lambda)")
    rows = np.loadtxt(path, delimiter=",", comments="#", skiprows=_header_line(path) + 1, ndmin=2)
    if rows.shape[1] != N_COEFFICIENTS + 1:
        raise ValueError(f"coefficient table {path} must have {N_COEFFICIENTS + 1} columns {COLUMNS}")
    for row in rows:
        if not np.all(np.isfinite(row)):
            raise ValueError(f"coefficient table {path}: the row of lambda {row[0]:g} holds a value that is not finite")
        if not 0.0 <= row[0] <= 1.0:
            raise ValueError(f"coefficient table {path}: lambda {row[0]:g} is outside [0, 1]")
    table = {}
    for row in rows:
        key = round(float(row[0]), 6)  # the key theta_for_lambda looks up
        if key in table:
            raise ValueError(f"coefficient table {path}: two rows for lambda {key:g} (one row per lambda)")
        table[key] = row[1:].copy()
    return table


def theta_for_lambda(lam, path=TABLE_B8):
    """The theta row of the table for weighting factor lambda; ValueError if there is none."""
    table = load_table(path)
    key = round(float(lam), 6)
    if key not in table:
        known = ", ".join(f"{k:g}" for k in sorted(table))
        raise ValueError(f"lambda {lam} has no row in {Path(path).name} (known: {known})")
    return table[key]


def write_table(path, rows, comment=""):
    """Write {lambda: theta} in Table B.8's format."""
    lines = [f"# {line}" for line in comment.splitlines()] + [",".join(COLUMNS)]
    # lambda to the 6 decimals load_table keys on: 0.123 and 0.124 stay two rows
    lines += [",".join([f"{lam:.6g}"] + [f"{v:.12g}" for v in theta]) for lam, theta in sorted(rows.items())]
    Path(path).write_text("\n".join(lines) + "\n")


def _header_line(path):
    """The index of the header line, which must name COLUMNS in their order: a table whose
    columns are swapped or extra is refused, not read by position."""
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except UnicodeDecodeError as error:
        raise ValueError(f"coefficient table {path} is not UTF-8 text (byte {error.start})") from None
    for i, line in enumerate(lines):
        if line.startswith("lambda"):
            names = tuple(name.strip() for name in line.split(","))
            if names != COLUMNS:
                raise ValueError(f"coefficient table {path}: its header names the columns {', '.join(names)}; "
                                 f"expected {', '.join(COLUMNS)}")
            return i
    raise ValueError(f"coefficient table {path} has no header line starting with 'lambda'")
