"""The Tortuga ROV's data, in one parameter set that the allocation model, the plant and the
velocity controller take their values from. The paper gives none of these numbers. The geometry,
the sway damping, the interaction and the reading of eq. 9 are identified from paper 2's tables
by `seacosim tortuga-identify` (best reading: the paper's gain with eq. 9's rho as printed),
from the starting point docs/guide/tortuga.md records; the residuals are in docs/guide/tortuga.md. They are not
measured data. Thrust, surge and yaw damping and the masses are assumptions."""

from typing import NamedTuple, get_type_hints

import numpy as np

from seacosim.parameters import param


class TortugaParams(NamedTuple):
    """Assumed Tortuga 500 data (SI units)."""

    a: param("m", "longitudinal offset of the thrusters from the centre", min=0.0) = 0.303926
    b: param("m", "lateral offset; T1 (a, b), T2 (a, -b), T3 (-a, -b), T4 (-a, b)", min=0.0) = 0.199177
    f_max: param("N", "maximal thrust of one thruster, forward and reverse alike", min=0.0) = 40.0
    D_u: param("kg/s", "linearised surge damping", min=0.0) = 60.0
    D_v: param("kg/s", "linearised sway damping", min=0.0) = 59.73592
    D_r: param("kg.m2/s", "linearised yaw damping", min=0.0) = 8.0
    m_u: param("kg", "surge mass with added mass", min=1e-9) = 40.0
    m_v: param("kg", "sway mass with added mass", min=1e-9) = 50.0
    I_z: param("kg.m2", "yaw inertia with added inertia (I_z + N_rdot)", min=1e-9) = 2.5
    max_at: param("1", "maximal thrust attenuation of a thruster blown by another's jet", min=0.0, max=1.0) = 0.450602
    delta: param("rad", "angular half-width of the tandem interaction", min=0.0) = 0.208994
    max_at_hull: param("1", "maximal attenuation of a thruster whose jet hits the hull", min=0.0, max=1.0) = 0.314819
    delta_hull: param("rad", "angular half-width of the hull interaction", min=0.0) = 0.432740
    gamma_d: param("N.m", "torque bound of eq. 8 at full thrust", min=0.0) = 1e-3
    direction_tol: param("rad", "tolerance on eq. 7 (a 1-degree grid needs 1 deg)", min=0.0) = np.deg2rad(1.0)
    rho_reading: param("1", "reading of eq. 9's rho: 0 the physical ratio, 1 eq. 9 as printed, 2 eq. 9 with '-' "
                            "for its '+' (MODEL-NOTES)", min=0.0, max=2.0) = 1.0


VEHICLE = TortugaParams()


def same_as(name):
    """The annotation (unit, description, range) of TortugaParams' field `name`, for a parameter
    set that holds the same quantity."""
    return get_type_hints(TortugaParams, include_extras=True)[name]
