"""The MPC baseline (paper 1, section 4.3): its plans, and MpcHoming.fmu in its system."""

import numpy as np

from seacosim.controllers.mpc_homing.model import MpcSettings, _window_cost, plan, shifted
from seacosim.fmus.medusa_plant.model import MedusaParams
from seacosim.fmus.thruster_power.model import PowerParams
from seacosim.orchestration.shipped import SYSTEMS
from seacosim.orchestration.master import run
from seacosim.orchestration.system import load_system

CHI0W = (70.26, 70.26, 5.14, 0.0, 0.0, 0.0)


def test_plan_respects_bounds_and_beats_constant_commands():
    settings = MpcSettings(lam=0.5)
    commands = plan(CHI0W, settings)
    assert commands.shape == (60,)
    assert np.all((-60.0 <= commands) & (commands <= 60.0))
    args = (settings, MedusaParams(), PowerParams())
    state = np.array(CHI0W)
    best_constant = min(_window_cost(state, np.full(60, level), *args) for level in (20.0, 45.0, 60.0))
    assert _window_cost(state, commands, *args) < best_constant
    tight = plan(CHI0W, settings, plant=MedusaParams(a_min=10.0, a_max=30.0))
    assert np.all((10.0 <= tight) & (tight <= 30.0))


def test_warm_start_is_the_plan_moved_on():
    settings = MpcSettings()
    previous = np.arange(60.0)
    assert np.array_equal(shifted(previous, settings), np.concatenate([np.arange(10.0, 60.0), np.full(10, 59.0)]))


def test_mpc_fmu_replans_every_10_s_and_holds_1_s_samples(fmu_dir):
    columns, rows = run(load_system(SYSTEMS["medusa_mpc"], fmu_dir), stop_time=60.0)
    data = np.array(rows)
    t, a = data[:, 0], data[:, columns.index("Controller.a_port")]
    assert np.all(data[:, columns.index("Controller.a_starboard")] == 0.0)
    changes = t[1:][np.abs(np.diff(a)) > 1e-12]
    assert np.allclose(changes, np.round(changes), atol=1e-9)  # only at whole seconds
    d = np.hypot(data[:, columns.index("Plant.x")], data[:, columns.index("Plant.y")])
    assert d[-1] < d[0] - 2.0  # heading home (the vehicle makes about 7 cm/s)


def test_the_gradient_from_the_nominal_prefix_is_central_differences_of_whole_runs_bit_for_bit():
    """The compiled gradient starts each perturbed pair at sample k from the nominal run's state
    and sums there; run from sample 0 instead, every pair gives the same numbers."""
    from seacosim.controllers.mpc_homing import model

    rng = np.random.default_rng(3)
    plant, power = MedusaParams(), PowerParams()
    for lam, failed in ((0.05, 1), (0.5, 2), (0.95, 1)):
        settings = MpcSettings(lam=lam, failed_thruster=failed)
        state = np.array(CHI0W) + rng.normal(0.0, 1.0, 6) * (10.0, 10.0, 1.0, 0.1, 0.01, 0.01)
        commands = rng.uniform(-70.0, 70.0, 60)  # some beyond the bounds: saturated
        whole = np.empty(60)
        for k in range(60):
            up, down = commands.copy(), commands.copy()
            up[k] += 1e-4
            down[k] -= 1e-4
            whole[k] = (model._COST(state, up, settings, plant, power) - model._COST(state, down, settings, plant, power)) / 2e-4
        assert np.array_equal(model._GRADIENT(state, commands, settings, plant, power, 1e-4), whole)
