"""The Tortuga ROV's data, in one parameter set that the allocation model, the plant and the
velocity controller take their values from. The paper gives none of these numbers: each is an
assumption, stated in the component READMEs. The geometry and the interaction are the starting
point that MODEL-NOTES (item 4) records for paper 2's Table 1 (thrusters at (+-0.3, +-0.2) m,
tandem interaction 0.4 - 0.5 within 12 deg, hull interaction 0.3 within 25 deg; one strength,
0.45, for every pair here): with them the 1-degree LUT gives Table 1's beta_d = 0 rows within
1 deg and 0.1 points. Not yet fitted to the beta_d = 50 rows, Table 2 or the mean gain."""

from typing import NamedTuple, get_type_hints

import numpy as np

from ..parameters import param


class TortugaParams(NamedTuple):
    """Assumed Tortuga 500 data (SI units)."""

    a: param("m", "longitudinal offset of the thrusters from the centre", min=0.0) = 0.30
    b: param("m", "lateral offset; T1 (a, b), T2 (a, -b), T3 (-a, -b), T4 (-a, b)", min=0.0) = 0.20
    f_max: param("N", "maximal thrust of one thruster, forward and reverse alike", min=0.0) = 40.0
    D_u: param("kg/s", "linearised surge damping", min=0.0) = 60.0
    D_v: param("kg/s", "linearised sway damping", min=0.0) = 60.0
    D_r: param("kg.m2/s", "linearised yaw damping", min=0.0) = 8.0
    m_u: param("kg", "surge mass with added mass", min=1e-9) = 40.0
    m_v: param("kg", "sway mass with added mass", min=1e-9) = 50.0
    I_z: param("kg.m2", "yaw inertia with added inertia (I_z + N_rdot)", min=1e-9) = 2.5
    max_at: param("1", "maximal thrust attenuation of a thruster blown by another's jet", min=0.0, max=1.0) = 0.45
    delta: param("rad", "angular half-width of the tandem interaction", min=0.0) = np.deg2rad(12.0)
    max_at_hull: param("1", "maximal attenuation of a thruster whose jet hits the hull", min=0.0, max=1.0) = 0.3
    delta_hull: param("rad", "angular half-width of the hull interaction", min=0.0) = np.deg2rad(25.0)
    gamma_d: param("N.m", "torque bound of eq. 8 at full thrust", min=0.0) = 1e-3
    direction_tol: param("rad", "tolerance on eq. 7 (a 1-degree grid needs 1 deg)", min=0.0) = np.deg2rad(1.0)
    rho_reading: param("1", "reading of eq. 9's rho: 0 the physical ratio, 1 eq. 9 as printed, 2 eq. 9 with '-' "
                            "for its '+' (MODEL-NOTES)", min=0.0, max=2.0) = 0.0


VEHICLE = TortugaParams()


def same_as(name):
    """The annotation (unit, description, range) of TortugaParams' field `name`, for a parameter
    set that holds the same quantity."""
    return get_type_hints(TortugaParams, include_extras=True)[name]
