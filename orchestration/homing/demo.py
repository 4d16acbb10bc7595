"""The main job (`seacosim demo`, which builds the FMUs first): co-simulate the MEDUSA Fourier
homing system from the paper's worst case chi0w (CSV, PNG, metrics); then the batch engine's table of the switching
law and the Fourier laws for lambda = 0.05, 0.50, 0.95 with their trajectories."""

import csv
from pathlib import Path

import numpy as np

from seacosim.fmus.medusa_plant.model import thrusters_working
from seacosim.orchestration.cosim import DEFAULT_FMUS
from seacosim.orchestration.homing.batch import simulate_batch
from seacosim.orchestration.homing.closed_loop import TRAJECTORY_COLUMNS, HomingSetup
from seacosim.orchestration.homing.laws import law_coefficients
from seacosim.orchestration.homing.runs import CHI0_WORST, simulate_one, summary
from seacosim.orchestration.homing.metrics import standardised_costs
from seacosim.orchestration.homing.plots import plot_homing
from seacosim.orchestration.homing.results import run_homing_system
from seacosim.progress import bar

RUNS = (("switching", None), ("fourier", 0.05), ("fourier", 0.50), ("fourier", 0.95))


def run_demo(output="results", *, setup=HomingSetup(), fmu_dir=DEFAULT_FMUS):
    output = Path(output)
    output.mkdir(parents=True, exist_ok=True)
    csv_path, png_path = output / "medusa_fourier.csv", output / "medusa_fourier.png"
    metrics = run_homing_system("medusa_fourier", output=csv_path, plot=png_path, fmu_dir=fmu_dir)
    print("\nco-simulation of the FMUs, system medusa_fourier (FourierHoming, lambda = 0.05), Gauss-Seidel:")
    print("\n".join(f"  {key:8s} {value}" for key, value in metrics.items()))
    print(f"wrote {csv_path} and {png_path}\n")
    homing_table(output, setup)


def homing_table(output, setup):
    rows, curves = [], {}
    for law, lam in bar(RUNS, desc="homing table, batch engine and reference path", unit="law"):
        coeffs = law_coefficients(law, lam)
        costs = simulate_batch(law, CHI0_WORST, coeffs, setup=setup)[0]
        _, trajectory = simulate_one(law, CHI0_WORST, coeffs, setup=setup)
        label = "switching (reference)" if lam is None else f"Fourier, lambda = {lam:.2f}"
        row = {"law": label, **summary(costs, setup, lam)}
        if lam is not None:
            row.update(standardised_costs(row["J_ISE"], row["J_E"], lam))
        rows.append(row)
        # a_port, a_starboard as applied: the laws command the working thruster within bounds only
        columns = {name: trajectory[:, k] for k, name in enumerate(TRAJECTORY_COLUMNS)}
        columns["port_working"], columns["starboard_working"] = thrusters_working(
            setup.conditions.failed_thruster, setup.conditions.fault_time, columns["time"])
        curves[label] = columns
    keys = list(dict.fromkeys(k for row in rows for k in row))
    with open(output / "homing_metrics.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=keys)
        writer.writeheader()
        writer.writerows(rows)
    plot_homing(curves, output / "homing.png", R_f=setup.R_f)
    print(format_table(rows))
    print(f"\nwrote {output / 'homing_metrics.csv'} and {output / 'homing.png'}")
    return rows


def format_table(rows):
    head = f"{'law':24s} {'J_ISE (m^2 s)':>14s} {'J_E (J)':>10s} {'t_first (s)':>12s} {'t_stay (s)':>11s} {'ISE std':>8s} {'E std':>7s} {'Tot std':>8s}"
    lines = [head, "-" * len(head)]
    for row in rows:
        cells = [f"{row['law']:24s}", f"{row['J_ISE']:14.5g}", f"{row['J_E']:10.5g}"]
        cells += [f"{_num(row['t_first']):>12s}", f"{_num(row['t_stay']):>11s}"]
        cells += [f"{_num(row.get(k), '.3f'):>{w}s}" for k, w in (("J_ISE_std", 8), ("J_E_std", 7), ("J_Tot_std", 8))]
        lines.append(" ".join(cells))
    lines.append("std: against the paper's reference values J_ISE(ref) = 5.1006e6, J_E(ref) = 5.3712e4 (Table 2); "
                 "times for R_f = 5 m")
    return "\n".join(lines)


def _num(value, fmt=".1f"):
    return "-" if value is None or (isinstance(value, float) and np.isnan(value)) else format(value, fmt)
