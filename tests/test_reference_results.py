"""Each FMU reproduces the reference result shipped in its component folder, and the reference
still follows from model.py."""

import numpy as np
import pytest

from seacosim import reference_results as reference

from fmu_helpers import instance


@pytest.mark.parametrize("name", reference.names())
def test_reference_csv_follows_from_the_model(name):
    columns, rows = reference.read(name)
    expected_columns, expected = reference.reference(name)
    assert columns == expected_columns
    assert np.array(rows) == pytest.approx(np.array(expected), rel=1e-13, abs=1e-13)


def fmu_rows(name, fmus):
    return reference.reproduce(name, lambda label, parameters: instance(fmus[name], label, parameters))


@pytest.mark.parametrize("name", reference.names())
def test_fmu_reproduces_its_reference_result(name, fmus):
    _, rows = reference.read(name)
    assert np.array(fmu_rows(name, fmus)) == pytest.approx(np.array(rows), rel=1e-12, abs=1e-12)
