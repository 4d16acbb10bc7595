"""Paper 1, section 4.4.2: a constant current of 0.5 v_f along -y, from point A (Table 5)."""

import numpy as np

from seacosim.orchestration.homing.batch import simulate_batch
from seacosim.orchestration.homing.closed_loop import HomingSetup
from seacosim.orchestration.homing.runs import V_F
from seacosim.orchestration.homing.metrics import reach_times

POINT_A = (-86.0, -19.0, np.pi / 2, 0.0, 0.0, 0.0)
DRIFT = HomingSetup().conditions._replace(current_y=-0.5 * V_F)  # the failed starboard thruster, the current


def test_every_fourier_law_reaches_5_m_under_half_v_f_current(table_b8):
    setup = HomingSetup(conditions=DRIFT, R_f=5.0)
    lams = sorted(table_b8)
    out = simulate_batch("fourier", POINT_A, [table_b8[lam] for lam in lams], setup=setup)
    times = {lam: reach_times(row[2], row[3], setup.n_steps, setup.dT) for lam, row in zip(lams, out)}
    print("\nlambda: t_first / t_stay (s), R_f = 5 m, current 0.5 v_f along -y from A")
    for lam, (t_first, t_stay) in times.items():
        print(f"  {lam:.2f}: {t_first} / {t_stay}")
    assert all(t_first is not None and t_first < 1600.0 for t_first, _ in times.values())


def test_current_changes_the_run(table_b8):
    calm = simulate_batch("fourier", POINT_A, table_b8[0.5])
    drift = simulate_batch("fourier", POINT_A, table_b8[0.5], setup=HomingSetup(conditions=DRIFT))
    assert abs(drift[0, 0] / calm[0, 0] - 1) > 1e-3
