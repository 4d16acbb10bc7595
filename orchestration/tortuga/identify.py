"""Fit the Tortuga data the paper does not give to paper 2's published results (`seacosim
tortuga-identify`): Table 1 (beta_d = 0 and 50 deg, every rho_min: angles and gains), Table 2
(COBYLA from its alpha_init column, beta_d = 1 .. 10 deg, rho_min = 1: angles; the column itself
against this LUT) and the +42.6 % mean gain, with
the project's own brute force (a coarse grid during the fit) and COBYLA.

The unknowns: the thruster offsets a, b, the sway damping D_v (D_u fixed: Table 1's ratios are
scaled by D_u / D_v), the tandem interaction max_at, delta and the hull interaction
max_at_hull, delta_hull. The readings of the paper's typos that are fitted apart, named
"GAIN:RHO": the gain (`Gains.paper` or `Gains.linear_programme`) and eq. 9's rho (`physical`,
`eq9` as printed, `eq9-minus` with '-' for its '+'; TortugaParams.rho_reading). The residuals
are in the paper's numbering (its T1 .. T4 are T2, T1, T4, T3 here).
"""

import json
from typing import NamedTuple

import numpy as np
from scipy.optimize import minimize

from seacosim.controllers.tortuga_steering.lut import BETAS_DEG, RHO_MINS, lookup
from seacosim.controllers.tortuga_steering.lut_search import generate
from seacosim.controllers.tortuga_steering.online import solve
from seacosim.fmus.tortuga_allocation.model import TortugaParams

PAPER_ORDER = [1, 0, 3, 2]  # the paper's T1 .. T4 are T2, T1, T4, T3 here
TABLE_1 = {  # beta_d (deg): per rho_min 0.2 .. 1.0, (alpha_1 .. alpha_4 in deg, gain in %), paper 2, Table 1
    0.0: [(12, -11, 12, -11, 38.6), (21, -23, 21, -23, 31.1), (31, -31, 31, -31, 21.2), (39, -39, 39, -39, 9.9),
          (45, -45, 45, -45, 0.0)],
    50.0: [(66, 39, 58, 38, 89.9), (-9, 108, 59, 36, 44.6), (-9, 108, 59, 36, 44.6), (106, 3, 82, 13, 21.7),
           (106, 3, 82, 13, 21.7)],  # "_9" read as -9 (MODEL-NOTES)
}
TABLE_2 = {  # beta_d (deg): COBYLA's alpha (deg), rho_min = 1, paper 2, Table 2
    1: (46.8234, -43.507, 46.1539, -45.4857), 2: (48.0996, -43.5806, 47.8306, -44.3519),
    3: (49.8186, -42.3043, 49.0182, -44.5527), 4: (50.9131, -42.7334, 50.817, -42.997),
    5: (52.4024, -41.9916, 52.179, -42.5913), 6: (52.8238, -43.9855, 54.5375, -39.46),
    7: (54.5752, -42.4327, 55.605, -39.7767), 8: (56.5241, -40.3634, 56.4328, -40.5938),
    9: (58.7053, -37.6829, 56.9459, -42.0479), 10: (58.9781, -39.7322, 59.4168, -38.6675),
}
# Table 2's alpha_init column: the LUT entries at rho_min = 1 it starts COBYLA from, the 0-degree
# one up to 5 deg and the 10-degree one from 6 deg
TABLE_2_START = {0.0: (45, -45, 45, -45), 10.0: (55, -35, 55, -35)}
MEAN_GAIN = 42.6  # %, over the whole LUT
FITTED = ("a", "b", "D_v", "max_at", "delta", "max_at_hull", "delta_hull")
BOUNDS = {"a": (0.1, 0.6), "b": (0.1, 0.6), "D_v": (20.0, 180.0), "max_at": (0.0, 0.9), "delta": (0.05, 0.8),
          "max_at_hull": (0.0, 0.9), "delta_hull": (0.05, 0.8)}
RHO_READINGS = {"physical": 0.0, "eq9": 1.0, "eq9-minus": 2.0}
GAIN_COLUMNS = {"paper": "gain", "linear_programme": "lp_gain"}  # the LUT's column of each gain reading
READINGS = tuple(f"{gain}:{rho}" for gain in ("paper", "linear_programme") for rho in RHO_READINGS)


def parse_reading(reading):
    """(gain attribute of `Gains`, rho_reading) of a "GAIN:RHO" name; ValueError naming it."""
    if reading not in READINGS:
        raise ValueError(f"reading {reading!r}: expected one of {', '.join(READINGS)}")
    gain, rho = reading.split(":")
    return gain, RHO_READINGS[rho]
# what one residual is worth in the objective: 5 deg of a Table 1 angle, 5 points of gain, 1 deg of Table 2
SCALE = {"angle": 5.0, "gain": 5.0, "table2": 1.0}
MISSING = 60.0  # deg or points charged for a cell the grid finds no configuration for


class Residuals(NamedTuple):
    table1_angles: dict  # (beta_d, rho_min) -> 4 differences, deg
    table1_gains: dict  # (beta_d, rho_min) -> difference, points
    table2: dict  # beta_d -> 4 differences, deg: COBYLA from Table 2's own alpha_init column
    table2_start: dict  # beta_d (0, 10) -> 4 differences, deg: this LUT's entry against that column
    table2_from_lut: dict  # beta_d -> 4 differences, deg: COBYLA from this LUT's entry (the whole chain)
    mean_gain: float  # points


def _wrap_deg(d):
    return (np.asarray(d, dtype=float) + 180.0) % 360.0 - 180.0


def residuals(p, reading="paper:physical", step_deg=1.0, tolerance_deg=None):
    """Every published number's residual for data p (our - paper) under a "GAIN:RHO" reading."""
    gain_name, rho_reading = parse_reading(reading)
    p = p._replace(rho_reading=rho_reading)
    if tolerance_deg is not None:
        p = p._replace(direction_tol=np.deg2rad(tolerance_deg))
    table = generate(step_deg, p=p, progress=False, fill=False)  # an empty cell is a residual of its own
    gains = table[GAIN_COLUMNS[gain_name]]
    angles, gain_residuals = {}, {}
    for beta_deg, rows in TABLE_1.items():
        k = list(BETAS_DEG).index(beta_deg)
        for r, (*paper, gain) in enumerate(rows):
            ours = np.rad2deg(table["alpha"][k, r])[PAPER_ORDER]
            found = np.all(np.isfinite(ours))
            angles[(beta_deg, RHO_MINS[r])] = _wrap_deg(ours - paper) if found else np.full(4, MISSING)
            gain_residuals[(beta_deg, RHO_MINS[r])] = 100 * gains[k, r] - gain if found else MISSING
    inverse = np.argsort(PAPER_ORDER)
    published = {b: np.deg2rad(np.asarray(a, dtype=float))[inverse] for b, a in TABLE_2_START.items()}
    table2_start = {}
    for beta_deg, paper in TABLE_2_START.items():
        k = list(BETAS_DEG).index(beta_deg)
        ours = np.rad2deg(table["alpha"][k, -1])[PAPER_ORDER]
        table2_start[beta_deg] = _wrap_deg(ours - paper) if np.all(np.isfinite(ours)) else np.full(4, MISSING)
    table2, table2_from_lut = {}, {}
    for beta_deg, paper in TABLE_2.items():
        beta = np.deg2rad(beta_deg)
        start = published[0.0 if beta_deg <= 5 else 10.0]
        table2[beta_deg] = _wrap_deg(np.rad2deg(solve(beta, 1.0, start, p=p).alpha)[PAPER_ORDER] - paper)
        try:
            start = lookup(table, beta, 1.0)
        except IndexError:  # no row with a configuration at rho_min = 1
            table2_from_lut[beta_deg] = np.full(4, MISSING)
            continue
        table2_from_lut[beta_deg] = _wrap_deg(np.rad2deg(solve(beta, 1.0, start, p=p).alpha)[PAPER_ORDER] - paper)
    mean = 100 * np.nanmean(gains) - MEAN_GAIN if np.any(np.isfinite(gains)) else MISSING
    return Residuals(angles, gain_residuals, table2, table2_start, table2_from_lut, float(mean))


def objective(res):
    """The weighted sum of squared residuals."""
    return float(sum(np.sum(np.square(v / SCALE["angle"])) for v in res.table1_angles.values())
                 + sum((v / SCALE["gain"]) ** 2 for v in res.table1_gains.values())
                 + sum(np.sum(np.square(v / SCALE["table2"])) for v in res.table2.values())
                 + sum(np.sum(np.square(v / SCALE["angle"])) for v in res.table2_start.values())
                 + (res.mean_gain / SCALE["gain"]) ** 2)


def _params(x, base):
    values = {name: float(np.clip(v, *BOUNDS[name])) for name, v in zip(FITTED, x)}
    return base._replace(**values)


class Fit(NamedTuple):
    reading: str
    params: TortugaParams
    objective: float
    evaluations: int


def fit(reading, start=TortugaParams(), step_deg=3.0, maxiter=60, progress=print):
    """Nelder-Mead over FITTED from `start`, on a `step_deg` grid with a matching direction tolerance."""
    count = [0]

    def cost(x):
        count[0] += 1
        value = objective(residuals(_params(x, start), reading, step_deg, tolerance_deg=step_deg / 2))
        if progress and count[0] % 10 == 0:
            progress(f"  {reading}: {count[0]} evaluations, objective {value:.2f}")
        return value

    x0 = np.array([getattr(start, name) for name in FITTED])
    result = minimize(cost, x0, method="Nelder-Mead", options={"maxiter": maxiter, "xatol": 1e-3, "fatol": 1e-3})
    fitted = _params(result.x, start)._replace(rho_reading=parse_reading(reading)[1])
    return Fit(reading, fitted, float(result.fun), count[0])


def report(res):
    """Lines of every residual."""
    lines = ["Table 1 (our - paper, in the paper's numbering):"]
    for (beta, rho), d in res.table1_angles.items():
        lines.append(f"  beta_d {beta:4.0f} deg, rho_min {rho:.1f}: angles {np.round(d, 1)} deg, "
                     f"gain {res.table1_gains[(beta, rho)]:+.1f} points")
    for name, values in (("from its own alpha_init column", res.table2), ("from this LUT's entry", res.table2_from_lut)):
        lines.append(f"Table 2 (COBYLA {name}, rho_min 1): RMS {table2_rms(values):.2f} deg; largest per beta_d: "
                     + ", ".join(f"{b}: {np.max(np.abs(d)):.1f}" for b, d in values.items()))
    lines.append("Table 2's alpha_init column (this LUT at rho_min 1): "
                 + ", ".join(f"beta_d {b:g}: {np.round(d, 1)} deg" for b, d in res.table2_start.items()))
    lines.append(f"mean gain over the LUT: {res.mean_gain:+.1f} points against +{MEAN_GAIN} %")
    return lines


def table2_rms(values):
    return float(np.sqrt(np.mean(np.square(np.concatenate(list(values.values()))))))


def write(path, fit_result, res):
    data = {"reading": fit_result.reading, "objective": objective(res),  # at the final check
            "params": {name: float(v) for name, v in fit_result.params._asdict().items()},
            "residuals": {"table1_angles_deg": {f"{b:g}/{r:g}": list(map(float, d)) for (b, r), d in res.table1_angles.items()},
                          "table1_gains_points": {f"{b:g}/{r:g}": float(d) for (b, r), d in res.table1_gains.items()},
                          "table2_deg": {str(b): list(map(float, d)) for b, d in res.table2.items()},
                          "table2_alpha_init_deg": {f"{b:g}": list(map(float, d)) for b, d in res.table2_start.items()},
                          "table2_from_lut_deg": {str(b): list(map(float, d)) for b, d in res.table2_from_lut.items()},
                          "mean_gain_points": res.mean_gain}}
    with open(path, "w") as f:
        json.dump(data, f, indent=2)
