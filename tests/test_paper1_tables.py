"""Paper 1's numbers from chi0w, with the MODEL-NOTES readings (the batch engine)."""

import pytest

from seacosim.orchestration.homing.batch import simulate_batch
from seacosim.orchestration.homing.laws import law_coefficients
from seacosim.orchestration.homing.metrics import standardised_costs

from paper_values import NOTES_FOURIER, PAPER_SWITCHING

# paper 1, Table 3: J_ISE(std), J_E(std), J_Tot(std)
TABLE3 = {0.05: (0.741, 0.908, 0.750), 0.50: (0.754, 0.860, 0.807), 0.95: (0.867, 0.824, 0.826)}


@pytest.fixture(scope="module")
def fourier_costs(chi0w):
    lams = sorted(NOTES_FOURIER)
    out = simulate_batch("fourier", chi0w, [law_coefficients("fourier", lam) for lam in lams])
    return {lam: (row[0], row[1]) for lam, row in zip(lams, out)}


@pytest.mark.parametrize("lam", sorted(NOTES_FOURIER))
def test_fourier_laws_match_model_notes_to_0_1_percent(lam, fourier_costs):
    J_ISE, J_E = fourier_costs[lam]
    assert J_ISE == pytest.approx(NOTES_FOURIER[lam][0], rel=1e-3)
    assert J_E == pytest.approx(NOTES_FOURIER[lam][1], rel=1e-3)


def test_switching_law_matches_table_2(chi0w):
    J_ISE, J_E = simulate_batch("switching", chi0w, law_coefficients("switching"))[0, :2]
    print(f"switching from chi0w: J_ISE {J_ISE:.5g} ({J_ISE / PAPER_SWITCHING[0] - 1:+.2%} vs paper), "
          f"J_E {J_E:.5g} ({J_E / PAPER_SWITCHING[1] - 1:+.2%})")
    assert J_ISE == pytest.approx(PAPER_SWITCHING[0], rel=0.02)
    assert J_E == pytest.approx(PAPER_SWITCHING[1], rel=0.005)


@pytest.mark.parametrize("lam", sorted(TABLE3))
def test_table_3_standardised_costs(lam, fourier_costs):
    row = standardised_costs(*fourier_costs[lam], lam)
    ise, energy, tot = TABLE3[lam]
    assert row["J_ISE_std"] == pytest.approx(ise, abs=0.01)
    assert row["J_E_std"] == pytest.approx(energy, abs=0.01)
    assert row["J_Tot_std"] == pytest.approx(tot, abs=0.01)
    assert row["IF_Tot"] == pytest.approx(100 * (1 - row["J_Tot_std"]))
