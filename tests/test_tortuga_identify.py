"""The identification of the Tortuga data from paper 2's tables: every published number gets a
residual, the fit never ends worse than its start, and the command writes a parameter set."""

import json

import numpy as np
import pytest

from seacosim.cli import main
from seacosim.fmus.tortuga_allocation.model import TortugaParams
from seacosim.orchestration.tortuga import identify


def test_every_published_number_has_a_residual():
    res = identify.residuals(TortugaParams(), "paper:physical", step_deg=5.0, tolerance_deg=2.5)
    assert set(res.table1_angles) == set(res.table1_gains) == {(b, r) for b in (0.0, 50.0) for r in identify.RHO_MINS}
    assert set(res.table2) == set(range(1, 11))
    assert all(v.shape == (4,) and np.all(np.isfinite(v)) for v in [*res.table1_angles.values(), *res.table2.values()])
    assert np.isfinite(res.mean_gain) and np.isfinite(identify.objective(res))


@pytest.mark.slow
def test_fit_never_ends_worse_than_its_start_and_the_command_writes_the_set(tmp_path):
    start = TortugaParams()
    before = identify.objective(identify.residuals(start, "paper:eq9", 10.0, tolerance_deg=5.0))
    found = identify.fit("paper:eq9", start, step_deg=10.0, maxiter=3, progress=None)
    assert found.params.rho_reading == 1.0
    assert found.objective <= before + 1e-9
    for name in identify.FITTED:
        low, high = identify.BOUNDS[name]
        assert low <= getattr(found.params, name) <= high
    output = tmp_path / "identified.json"
    assert main(["tortuga-identify", "--readings", "linear_programme:physical", "--step-deg", "10", "--maxiter", "1",
                 "--output", str(output)]) == 0
    data = json.loads(output.read_text())
    assert data["reading"] == "linear_programme:physical" and set(identify.FITTED) <= set(data["params"])
    assert len(data["residuals"]["table1_angles_deg"]) == 10 and len(data["residuals"]["table2_deg"]) == 10
    assert main(["tortuga-identify", "--readings", "nonsense"]) == 2
