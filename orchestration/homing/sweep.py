"""The lambda sweep of paper 1 (section 4.2): each Fourier law of a coefficient table (Table B.8,
or an optimiser's) from chi0w, standardised against the reference law, as in Table 3, with
plots like Fig. 5a (Pareto front), Fig. 5b (improvement factors) and Fig. 6 (control action
over alpha)."""

import csv
from pathlib import Path

import numpy as np

from seacosim.controllers.fourier_homing.coefficients import TABLE_B8, load_table
from seacosim.orchestration.homing.laws import law_coefficients
from seacosim.orchestration.homing.runs import CHI0_WORST, simulate_one
from seacosim.orchestration.homing.metrics import standardised_costs


def sweep_point(job):
    """J_ISE, J_E of one law from chi0w (the reference path: no compilation in a fresh worker)."""
    law, coeffs = job
    costs, _ = simulate_one(law, CHI0_WORST, np.asarray(coeffs), record=False)
    return costs[0], costs[1]


def lambda_sweep(table=TABLE_B8, map_points=None):
    """Rows of Table 3 for every lambda of the table, against the switching law's own costs
    (`*_ref` columns) and against the paper's reference values (`*_std` columns)."""

    thetas = load_table(table)
    jobs = {("switching", tuple(law_coefficients("switching")))} | {("fourier", tuple(t)) for t in thetas.values()}
    results = map_points(sweep_point, sorted(jobs)) if map_points else {job: sweep_point(job) for job in jobs}
    ref_ise, ref_e = results[("switching", tuple(law_coefficients("switching")))]
    rows = []
    for lam, theta in sorted(thetas.items()):
        J_ISE, J_E = results[("fourier", tuple(theta))]
        row = {"lambda": lam, "J_ISE": J_ISE, "J_E": J_E, **standardised_costs(J_ISE, J_E, lam)}
        row.update({f"{k}_own_ref": v for k, v in standardised_costs(J_ISE, J_E, lam, ref_ise, ref_e).items()})
        rows.append(row)
    return rows


def write_sweep(rows, folder, table=TABLE_B8):
    from seacosim.controllers.fourier_homing.model import fourier_series
    from seacosim.orchestration.figures import plt, save

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / "lambda_sweep.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    lam = np.array([r["lambda"] for r in rows])
    fig, ax = plt.subplots(figsize=(6, 5), layout="constrained")
    ax.plot([r["J_E_std"] for r in rows], [r["J_ISE_std"] for r in rows], "o-")
    for k, ((J_E, J_ISE), lams) in enumerate(_coincident(rows).items()):  # above and below the front in turn
        ax.annotate(", ".join(f"{v:.2f}" for v in lams), (J_E, J_ISE), xytext=(5, 4) if k % 2 else (-5, -4),
                    textcoords="offset points", ha="left" if k % 2 else "right", va="bottom" if k % 2 else "top",
                    fontsize=7)
    ax.set(xlabel="J_E / J_E(ref)", ylabel="J_ISE / J_ISE(ref)",
           title="Pareto front (paper 1, Fig. 5a), labels: lambda")
    ax.margins(0.1)  # room for the labels of the end points
    save(fig, folder / "pareto_front.png")
    fig, ax = plt.subplots(figsize=(6, 4), layout="constrained")
    for key, what in (("IF_ISE", "distance, J_ISE"), ("IF_E", "energy, J_E"), ("IF_Tot", "weighted, J_Tot")):
        ax.plot(lam, [r[key] for r in rows], "o-", label=f"{key} ({what})")
    ax.set(xlabel="lambda", ylabel="improvement factor (%)", title="Improvement factors (paper 1, Fig. 5b)")
    ax.legend(fontsize=8)
    save(fig, folder / "improvement_factors.png")
    alpha = np.linspace(-np.pi, np.pi, 361)
    thetas = sorted(load_table(table).items())
    colours = plt.cm.viridis(np.linspace(0, 1, len(thetas)))  # 19 laws: a scale, not a legend of repeated colours
    fig, ax = plt.subplots(figsize=(7, 4), layout="constrained")
    for (lam_k, theta), colour in zip(thetas, colours):
        ax.plot(np.rad2deg(alpha), np.clip(fourier_series(np.cos(alpha), np.sin(alpha), theta), -60, 60),
                lw=0.8, color=colour)
    scale = plt.cm.ScalarMappable(plt.Normalize(thetas[0][0], thetas[-1][0]), "viridis")
    fig.colorbar(scale, ax=ax, label="lambda")
    ax.set(xlabel="alpha (deg)", ylabel="portside command a_p (%)", title="Control action over alpha (paper 1, Fig. 6)")
    save(fig, folder / "control_action.png")
    return folder


def _coincident(rows):
    """{(J_E_std, J_ISE_std): [lambda, ...]}: one label for the lambdas whose laws land on the
    same point (Table B.8 has some equal rows)."""
    points = {}
    for r in rows:
        points.setdefault((round(r["J_E_std"], 3), round(r["J_ISE_std"], 3)), []).append(r["lambda"])
    return points
