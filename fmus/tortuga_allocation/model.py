"""Tortuga ROV with four steerable horizontal thrusters (paper 2: Tortuga steering).

Thrust allocation and the steering objective: configuration matrix T (eq. 3), Gaussian
thruster-thruster and thruster-hull interaction (section 2.4), velocity gains G_x, G_y and
V_g (eq. 6), the direction (eq. 7), torque (eq. 8) and manoeuvrability (eqs. 9-10)
constraints, the Gramian objective G_m (eq. 12), and allocation f = T+ tau (eq. 13) with
attenuation compensation and thrust saturation.

Errata and gaps relied on (MODEL-NOTES, paper 2, item 3):
- the moment row of T is D_i = x_i sin(alpha_i) - y_i cos(alpha_i) (the printed x sin + y cos
  disagrees with the Gramian's D_i; only this one makes the closed form equal python-control's gram);
- sigma = delta / sqrt(-2 ln 0.05), so that each Gaussian factor is 0.05 at delta (the printed
  sqrt(delta^2 / (2 ln 0.05)) is the root of a negative number);
- At_i = 1 - sum_j maxAt_ji G_ji (the printed sentence is garbled), minus the hull term;
- rho is the physical ratio sum_i |At_i sin(alpha_i - beta_d)| / sum_i At_i cos(alpha_i - beta_d)
  (with D_u = D_v; eq. 9 as printed fits neither table), see `manoeuvrability`;
- G_m uses |sum_i At_i sin(alpha_i - beta_d)| in its transverse constraint.

The paper gives no Tortuga data: every number in TortugaParams (`fmus/tortuga_vehicle.py`) is an assumption (docs/guide/tortuga.md).
Angles in rad, forces in N, lengths in m. Functions take floats or numpy arrays (broadcast over
configurations: the last axis of `alpha` is the thruster index).
"""

from functools import lru_cache
from typing import NamedTuple

import numpy as np

from seacosim.conventions import wrap
from seacosim.jit import jitable
from seacosim.fmus.tortuga_vehicle import TortugaParams  # noqa: F401  (the data set these functions take; imported from here)


N_THRUSTERS = 4


@lru_cache(maxsize=64)
def positions(p):
    """Thruster coordinates (x_i, y_i) in the body frame; T1 and T3, T2 and T4 are diagonal pairs."""
    return np.array([p.a, p.a, -p.a, -p.a]), np.array([p.b, -p.b, -p.b, p.b])


@jitable
def gaussian(angle, delta):
    """exp(-angle^2 / (2 sigma^2)) with sigma = delta / sqrt(-2 ln 0.05): 0.05 at |angle| = delta."""
    sigma2 = delta * delta / (-2.0 * np.log(0.05))
    return np.exp(-wrap(angle) ** 2 / (2.0 * sigma2))


@lru_cache(maxsize=64)
def tandem_angles(p):
    """theta[i, j]: direction from T_i to T_j. T_j's jet blows T_i when both point along it."""
    x, y = positions(p)
    return np.arctan2(y[None, :] - y[:, None], x[None, :] - x[:, None])


@lru_cache(maxsize=64)
def hull_angles(p):
    """phi_i: direction from T_i to the hull centre; T_i's jet (alpha_i + pi) hits the hull along it."""
    x, y = positions(p)
    return np.arctan2(-y, -x)


@jitable
def pair_attenuation(alpha_i, alpha_j, theta_ij, p):
    """maxAt_ji G_ji: the attenuation of T_i by T_j's jet (section 2.4)."""
    return p.max_at * gaussian(alpha_j - theta_ij, p.delta) * gaussian(alpha_i - theta_ij, p.delta)


@jitable
def hull_attenuation(alpha_i, phi_i, p):
    """The attenuation of T_i by its own jet hitting the hull."""
    return p.max_at_hull * gaussian(alpha_i + np.pi - phi_i, p.delta_hull)


# the 12 ordered pairs (i, j), i != j (a thruster does not blow itself), and the matrix that sums
# each thruster's pair terms
_I, _J = np.nonzero(1 - np.eye(N_THRUSTERS, dtype=int))
_SUM_OVER_J = (_I[:, None] == np.arange(N_THRUSTERS)[None, :]).astype(float)


def attenuations(alpha, p):
    """At_i = 1 - sum_j maxAt_ji G_ji - hull_i, for alpha[..., i]."""
    alpha = np.asarray(alpha, dtype=float)
    theta, phi = tandem_angles(p), hull_angles(p)
    if alpha.size <= 256:
        # a few configurations (the online optimiser): all 12 pairs in one call
        pairs = pair_attenuation(alpha[..., _I], alpha[..., _J], theta[_I, _J], p)
        return 1.0 - hull_attenuation(alpha, phi, p) - pairs @ _SUM_OVER_J
    # a large grid: pair by pair, so that the temporaries stay small
    at = [1.0 - hull_attenuation(alpha[..., i], phi[i], p) for i in range(N_THRUSTERS)]
    for i, j in zip(_I, _J):
        at[i] = at[i] - pair_attenuation(alpha[..., i], alpha[..., j], theta[i, j], p)
    return np.stack(at, axis=-1)


@jitable
def attenuations_of(alpha, theta, phi, p):
    """`attenuations` of one configuration alpha (4,), thruster by thruster: the form the
    compiled online solver runs (theta = `tandem_angles(p)`, phi = `hull_angles(p)`)."""
    at = np.empty(N_THRUSTERS)
    for i in range(N_THRUSTERS):
        at[i] = 1.0 - hull_attenuation(alpha[i], phi[i], p)
        for j in range(N_THRUSTERS):
            if j != i:
                at[i] -= pair_attenuation(alpha[i], alpha[j], theta[i, j], p)
    return at


def configuration_matrix(alpha, p):
    """T (eq. 3): tau = [f_x, f_y, gamma_z] = T f, moment row D_i = x_i S_i - y_i C_i (erratum)."""
    x, y = positions(p)
    c, s = np.cos(alpha), np.sin(alpha)
    return np.stack([c, s, x * s - y * c], axis=-2)


# The sums over the thrusters below run thruster by thruster on alpha[..., i]: numpy vectorises
# each term over a grid of configurations, and compiled code on one configuration (the online
# solver) makes no temporary arrays. Term by term from 0, as np.sum adds four numbers.

@jitable
def velocity_gains(alpha, at, p):
    """G_x = sum At_i cos(alpha_i) / D_u, G_y = sum At_i sin(alpha_i) / D_v (section 3.2.1)."""
    s_x = s_y = 0.0
    for i in range(N_THRUSTERS):
        s_x = s_x + at[..., i] * np.cos(alpha[..., i])
        s_y = s_y + at[..., i] * np.sin(alpha[..., i])
    return s_x / p.D_u, s_y / p.D_v


@jitable
def velocity_gain(G_x, G_y, beta):
    """V_g, eq. 6."""
    return G_x * np.cos(beta) + G_y * np.sin(beta)


@jitable
def direction_error(G_x, G_y, beta):
    """arg(G_x, G_y) - beta_d, eq. 7, wrapped to (-pi, pi]."""
    return wrap(np.arctan2(G_y, G_x) - beta)


def torque(alpha, at, p):
    """Gamma at full thrust f_max on every thruster (eq. 8): f_max sum At_i D_i."""
    x, y = positions(p)
    return torque_at(alpha, at, x, y, p)


@jitable
def torque_at(alpha, at, x, y, p):
    """`torque` with the thruster positions given (x, y = `positions(p)`)."""
    moment = 0.0
    for i in range(N_THRUSTERS):
        moment = moment + at[..., i] * (x[i] * np.sin(alpha[..., i]) - y[i] * np.cos(alpha[..., i]))
    return p.f_max * moment


@jitable
def manoeuvrability(alpha, at, beta, p):
    """rho: velocity gain across beta_d over the gain along it (eq. 9, the physical reading).

    rho = (sum |At_i sin(alpha_i - beta)| / D_t) / (sum At_i cos(alpha_i - beta) / D_l), with
    D_l, D_t the damping along and across beta_d; with D_u = D_v, rho = tan p for Table 1's
    alpha = (p, -p, p, -p) at beta_d = 0. With p.rho_reading 1 or 2, eq. 9 as printed,
    |Gl_x |cos(beta)| +- Gl_y |sin(beta)|| / V_g, Gl_x = sum |At_i sin(alpha_i)| / D_u,
    Gl_y = sum |At_i cos(alpha_i)| / D_v (the absolute values of beta's cosine and sine keep the
    vehicle's mirror symmetries, which the LUT relies on beyond [0, 90] deg).
    """
    c, s = np.cos(beta), np.sin(beta)
    if p.rho_reading:  # eq. 9 as printed (1) or with '-' for its '+' (2)
        Gl_x = Gl_y = 0.0
        for i in range(N_THRUSTERS):
            Gl_x = Gl_x + np.abs(at[..., i] * np.sin(alpha[..., i]))
            Gl_y = Gl_y + np.abs(at[..., i] * np.cos(alpha[..., i]))
        Gl_x, Gl_y = Gl_x / p.D_u, Gl_y / p.D_v
        sign = 1.0 if p.rho_reading == 1 else -1.0
        G_x, G_y = velocity_gains(alpha, at, p)
        # |cos|, |sin|: as printed on Table 1's beta_d in [0, 90] deg, and mirror-symmetric beyond
        return np.abs(Gl_x * np.abs(c) + sign * Gl_y * np.abs(s)) / velocity_gain(G_x, G_y, beta)
    D_l = 1.0 / (c * c / p.D_u + s * s / p.D_v)
    D_t = 1.0 / (s * s / p.D_u + c * c / p.D_v)
    across = along = 0.0
    for i in range(N_THRUSTERS):
        across = across + np.abs(at[..., i] * np.sin(alpha[..., i] - beta))
        along = along + at[..., i] * np.cos(alpha[..., i] - beta)
    return (across / D_t) / (along / D_l)


def feasible(alpha, beta, rho_min, p):
    """(V_g, ok): the objective of problem (11) and whether its constraints hold."""
    at = attenuations(alpha, p)
    G_x, G_y = velocity_gains(alpha, at, p)
    ok = (np.abs(direction_error(G_x, G_y, beta)) <= p.direction_tol) & (np.abs(torque(alpha, at, p)) <= p.gamma_d)
    ok = ok & (manoeuvrability(alpha, at, beta, p) >= rho_min)
    return velocity_gain(G_x, G_y, beta), ok


def gramian_closed_form(alpha, at, p):
    """W_c of paper 2, section 3.2.2, for A = -diag(D_u/m_u, D_v/m_v, D_r/I_z), B = M^-1 T diag(At)."""
    T = configuration_matrix(alpha, p) * at[..., None, :]
    D = np.array([p.D_u, p.D_v, p.D_r])
    m = np.array([p.m_u, p.m_v, p.I_z])
    weights = 1.0 / (D[:, None] * m[None, :] + D[None, :] * m[:, None])
    return weights * (T @ np.swapaxes(T, -1, -2))


def gramian_objective(alpha, beta, p):
    """G_m = sqrt((G_11 cos beta)^2 + (G_22 sin beta)^2), eq. 12."""
    W = gramian_closed_form(alpha, attenuations(alpha, p), p)
    return np.hypot(W[..., 0, 0] * np.cos(beta), W[..., 1, 1] * np.sin(beta))


def allocate(tau, alpha, p):
    """f = T+ tau (eq. 13), compensated for attenuation and saturated.

    Returns (commanded thrusts f_i, realised [F_x, F_y, N_z]). Each command is divided by its
    At_i so that the attenuated thrust is what T+ asks for; if a command exceeds f_max, all are
    scaled by the same factor, which keeps the direction of tau.
    """
    at = attenuations(np.asarray(alpha, dtype=float), p)
    T = configuration_matrix(np.asarray(alpha, dtype=float), p)
    f = (np.linalg.pinv(T) @ np.asarray(tau, dtype=float)) / at
    peak = np.max(np.abs(f))
    if peak > p.f_max:
        f = f * (p.f_max / peak)
    return f, T @ (at * f)


def max_speed(alpha, beta, p):
    """The largest steady speed exactly along beta_d with zero torque that thrusts |f_i| <= f_max
    reach with the thrusters at alpha (linear damping: F_x = D_u u, F_y = D_v v). A linear
    programme over (f, s); 0 if only s = 0 is feasible."""
    from scipy.optimize import linprog

    alpha = np.asarray(alpha, dtype=float)
    T = configuration_matrix(alpha, p) * attenuations(alpha, p)
    demand = np.array([p.D_u * np.cos(beta), p.D_v * np.sin(beta), 0.0])
    A_eq = np.hstack([T, -demand[:, None]])
    bounds = [(-p.f_max, p.f_max)] * N_THRUSTERS + [(0.0, None)]
    result = linprog(c=[0.0] * N_THRUSTERS + [-1.0], A_eq=A_eq, b_eq=np.zeros(3), bounds=bounds, method="highs")
    return float(result.x[-1]) if result.status == 0 else 0.0


# The fixed 'vectored' layout of commercial ROVs, paper 2's (45, -45, 45, -45) deg for its T1 .. T4.
# Of the two 45-degree layouts it is the "eye" one, no jet on the hull, which the paper finds
# optimal at beta_d = 0, rho_min = 1; with the thrusters numbered here (T1 (a, b), T2 (a, -b),
# T3 (-a, -b), T4 (-a, b)) that is (-45, 45, -45, 45): the paper's T1 .. T4 are T2, T1, T4, T3 here,
# same angle sign (which also maps its beta_d = 0 rows of Table 1 onto this LUT's within 1 deg).
VECTORED = np.deg2rad([-45.0, 45.0, -45.0, 45.0])


_SIGNS = np.array([[1 - 2 * ((k >> i) & 1) for i in range(N_THRUSTERS)] for k in range(2**N_THRUSTERS)])


def vectored_full_power_speed(beta, p):
    """The vectored layout's largest speed along beta_d with every thruster at full power: each
    at +f_max or -f_max, whichever pattern gives most (a reversed thruster blows along alpha_i +
    pi, which is what its attenuation sees), V_g of eq. 6 times f_max."""
    directions = VECTORED + np.pi * (_SIGNS < 0)
    at = attenuations(directions, p)
    return float(np.max(p.f_max * velocity_gain(*velocity_gains(directions, at, p), beta)))


class Gains(NamedTuple):
    paper: float  # f_max V_g over the vectored layout's full-power speed along beta_d, minus 1 (Table 1)
    linear_programme: float  # f_max V_g over the vectored layout's best speed exactly along beta_d, zero torque
    realised: float  # both exactly along beta_d with zero torque (what pinv allocation realises)


def gain_over_vectored(alpha, beta, p):
    """The gains of a steering configuration over the vectored layout at beta_d (`Gains`).

    paper: the ratio paper 2 describes for Table 1, "the maximal achievable speed in beta_d
    direction" of each layout with the thrusters at full power: f_max V_g(alpha) over
    `vectored_full_power_speed`, minus 1. linear_programme: the same numerator over the vectored
    layout's largest speed exactly along beta_d with zero torque and |f_i| <= f_max (`max_speed`).
    realised: that linear programme for both layouts.
    """
    at = attenuations(np.asarray(alpha, dtype=float), p)
    speed = p.f_max * velocity_gain(*velocity_gains(np.asarray(alpha, dtype=float), at, p), beta)
    exact = max_speed(VECTORED, beta, p)
    return Gains(speed / vectored_full_power_speed(beta, p) - 1.0, speed / exact - 1.0,
                 max_speed(alpha, beta, p) / exact - 1.0)


def attenuation_jacobian(alpha, p):
    """dAt_i / dalpha_k for one configuration alpha (4,): the derivative of the Gaussians,
    d/dphi exp(-phi^2 / (2 sigma^2)) = -exp(...) phi / sigma^2."""
    alpha = np.asarray(alpha, dtype=float)
    theta, phi = tandem_angles(p), hull_angles(p)
    s2 = p.delta**2 / (-2.0 * np.log(0.05))
    s2h = p.delta_hull**2 / (-2.0 * np.log(0.05))
    J = np.zeros((N_THRUSTERS, N_THRUSTERS))
    for i in range(N_THRUSTERS):
        h = alpha[i] + np.pi - phi[i]
        J[i, i] += hull_attenuation(alpha[i], phi[i], p) * wrap(h) / s2h
        for j in range(N_THRUSTERS):
            if i != j:
                P = pair_attenuation(alpha[i], alpha[j], theta[i, j], p)
                J[i, i] += P * wrap(alpha[i] - theta[i, j]) / s2
                J[i, j] += P * wrap(alpha[j] - theta[i, j]) / s2
    return J


def problem_gradients(alpha, beta, p):
    """Analytic gradients over alpha (4,) of V_g (eq. 6), the direction error (eq. 7), the
    torque (eq. 8) and rho (eq. 9): four vectors of 4, for SLSQP."""
    alpha = np.asarray(alpha, dtype=float)
    x, y = positions(p)
    at = attenuations(alpha, p)
    J = attenuation_jacobian(alpha, p)
    c, s = np.cos(alpha), np.sin(alpha)
    G_x, G_y = velocity_gains(alpha, at, p)
    dG_x = (J.T @ c - at * s) / p.D_u
    dG_y = (J.T @ s + at * c) / p.D_v
    dV_g = dG_x * np.cos(beta) + dG_y * np.sin(beta)
    d_err = (G_x * dG_y - G_y * dG_x) / (G_x * G_x + G_y * G_y)
    arm = x * s - y * c
    d_torque = p.f_max * (J.T @ arm + at * (x * c + y * s))
    cb, sb = np.cos(beta), np.sin(beta)
    D_l = 1.0 / (cb * cb / p.D_u + sb * sb / p.D_v)
    D_t = 1.0 / (sb * sb / p.D_u + cb * cb / p.D_v)
    cross, along = at * np.sin(alpha - beta), at * np.cos(alpha - beta)
    sign = np.sign(cross)
    d_across = (J.T @ (sign * np.sin(alpha - beta)) + sign * at * np.cos(alpha - beta)) / D_t
    d_along = (J.T @ np.cos(alpha - beta) - at * np.sin(alpha - beta)) / D_l
    across_v, along_v = np.sum(np.abs(cross)) / D_t, np.sum(along) / D_l
    d_rho = (d_across * along_v - across_v * d_along) / along_v**2
    if p.rho_reading:  # eq. 9's readings: central differences
        step = 1e-7 * np.eye(N_THRUSTERS)
        rho = lambda a: manoeuvrability(a, attenuations(a, p), beta, p)  # noqa: E731
        d_rho = np.array([(rho(alpha + h) - rho(alpha - h)) / 2e-7 for h in step])
    return dV_g, d_err, d_torque, d_rho


def allocated_speed(alpha, beta, p):
    """The steady speed along beta_d that pinv allocation (eq. 13) with saturation gives at full
    thrust: tau along the damping-weighted direction of beta_d, scaled by `allocate` until a
    thruster saturates; with linear damping u = F_x / D_u, v = F_y / D_v."""
    demand = np.array([p.D_u * np.cos(beta), p.D_v * np.sin(beta), 0.0]) * 1e6  # far beyond f_max
    _, realised = allocate(demand, alpha, p)
    return float(realised[0] / p.D_u * np.cos(beta) + realised[1] / p.D_v * np.sin(beta))
