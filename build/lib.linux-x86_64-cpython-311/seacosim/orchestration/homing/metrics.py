"""Cost functions and figures of merit of paper 1 (eqs. 19, 37, 38) and times to reach.

J_ISE (eq. 20) and J_E (eq. 21) are accumulated in the closed loop itself
(`closed_loop.make_loop_step`); this module combines them.
"""

# Reference law values printed in paper 1, Table 2 (obtained from chi0w)
PAPER_J_ISE_REF = 5.1006e6  # m^2 s
PAPER_J_E_REF = 5.3712e4  # J


def total_cost(J_ISE, J_E, lam):
    """J_Tot = (1 - lambda) J_ISE + lambda J_E, eq. 19."""
    return (1.0 - lam) * J_ISE + lam * J_E


def standardised(J, J_ref):
    """J_(std) = J / J_(ref), eq. 38."""
    return J / J_ref


def improvement_factor(J, J_ref):
    """IF = (J_(ref) - J) / J_(ref) * 100 %, eq. 37."""
    return (J_ref - J) / J_ref * 100.0


def standardised_costs(J_ISE, J_E, lam, J_ISE_ref=PAPER_J_ISE_REF, J_E_ref=PAPER_J_E_REF):
    """One row of paper 1's Table 3.

    J_Tot(std) is (1 - lambda) J_ISE(std) + lambda J_E(std), which is what Table 3 prints
    (MODEL-NOTES, paper 1, item 5), not J_Tot / J_Tot(ref).
    """
    ise = standardised(J_ISE, J_ISE_ref)
    energy = standardised(J_E, J_E_ref)
    tot = total_cost(ise, energy, lam)
    return {
        "J_ISE_std": ise,
        "J_E_std": energy,
        "J_Tot_std": tot,
        "IF_ISE": improvement_factor(ise, 1.0),
        "IF_E": improvement_factor(energy, 1.0),
        "IF_Tot": improvement_factor(tot, 1.0),
    }


def reach_times(i_first, i_stay, n_steps, dT):
    """(t_first, t_stay) in seconds from the sample indices of the closed loop, None if never.

    t_first: first sample strictly inside R_f (Omega_r of eq. 15). t_stay: the sample from
    which the vehicle stays inside R_f up to T_f (the t_f of eq. 15).
    """
    t_first = None if i_first < 0 else round(float(i_first) * dT, 9)
    t_stay = None if i_stay > n_steps else round(float(i_stay) * dT, 9)
    return t_first, t_stay
