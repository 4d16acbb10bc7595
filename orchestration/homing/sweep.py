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
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from seacosim.controllers.fourier_homing.model import fourier_series

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / "lambda_sweep.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    lam = np.array([r["lambda"] for r in rows])
    fig, ax = plt.subplots(figsize=(6, 5), layout="constrained")
    ax.plot([r["J_E_std"] for r in rows], [r["J_ISE_std"] for r in rows], "o-")
    for r in rows:
        ax.annotate(f"{r['lambda']:.2f}", (r["J_E_std"], r["J_ISE_std"]), fontsize=7)
    ax.set(xlabel="J_E (std)", ylabel="J_ISE (std)", title="Pareto front (paper 1, Fig. 5a)")
    fig.savefig(folder / "pareto_front.png", dpi=120)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6, 4), layout="constrained")
    for key in ("IF_ISE", "IF_E", "IF_Tot"):
        ax.plot(lam, [r[key] for r in rows], "o-", label=key)
    ax.set(xlabel="lambda", ylabel="improvement factor (%)", title="Improvement factors (paper 1, Fig. 5b)")
    ax.legend()
    fig.savefig(folder / "improvement_factors.png", dpi=120)
    plt.close(fig)
    alpha = np.linspace(-np.pi, np.pi, 361)
    fig, ax = plt.subplots(figsize=(7, 4), layout="constrained")
    for lam_k, theta in sorted(load_table(table).items()):
        ax.plot(np.rad2deg(alpha), np.clip(fourier_series(np.cos(alpha), np.sin(alpha), theta), -60, 60),
                lw=0.8, label=f"{lam_k:.2f}")
    ax.set(xlabel="alpha (deg)", ylabel="a_p (%)", title="Control action over alpha (paper 1, Fig. 6)")
    ax.legend(fontsize=6, ncol=4)
    fig.savefig(folder / "control_action.png", dpi=120)
    plt.close(fig)
    return folder
