"""Bad parameters raise ValueError naming the parameter; the CLI prints it and exits non-zero."""

import json
import math
import subprocess
import sys

import pytest

from seacosim.fmus.medusa_plant.model import MedusaParams
from seacosim.orchestration.homing.batch import simulate_batch
from seacosim.orchestration.homing.closed_loop import HomingSetup
from seacosim.orchestration.homing.laws import law_coefficients
from seacosim.orchestration.homing.runs import simulate_one
from seacosim.cli import main

THETA = law_coefficients("fourier", 0.05)
IC = (70.26, 70.26, 5.14, 0, 0, 0)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"setup": HomingSetup(dT=0.0)}, "dT"),
        ({"setup": HomingSetup(dT=-0.1)}, "dT"),
        ({"setup": HomingSetup(conditions=HomingSetup().conditions._replace(substeps=0))}, "substeps"),
        ({"setup": HomingSetup(R_f=math.nan)}, "R_f"),
        ({"plant": MedusaParams(a_min=50.0, a_max=-50.0)}, "a_min"),
        ({"plant": MedusaParams(K=math.inf)}, "K"),
    ],
)
def test_bad_parameters_name_themselves(kwargs, name):
    with pytest.raises(ValueError, match=name):
        simulate_one("fourier", IC, THETA, record=False, **kwargs)
    with pytest.raises(ValueError, match=name):
        simulate_batch("fourier", IC, THETA, **kwargs)


def test_nan_in_initial_state():
    with pytest.raises(ValueError, match="initial state"):
        simulate_batch("fourier", (70.0, math.nan, 0, 0, 0, 0), THETA)
    with pytest.raises(ValueError, match="initial state"):
        simulate_one("fourier", (70.0, 1.0, math.nan, 0, 0, 0), THETA)


def test_unknown_lambda_and_law():
    with pytest.raises(ValueError, match="lambda 0.42"):
        law_coefficients("fourier", 0.42)
    with pytest.raises(ValueError, match="law"):
        simulate_batch("bang-bang", IC, THETA)
    with pytest.raises(ValueError, match="11 coefficients"):
        simulate_batch("fourier", IC, THETA[:5])


@pytest.mark.parametrize(
    "argv, name",
    [
        (["--lambda", "0.42"], "lambda 0.42"),
        (["--lambda", "0.05", "--dt", "0"], "dT"),
        (["--lambda", "0.05", "--ic", "1,nan,0"], "initial state"),
        (["--lambda", "0.05", "--a-min", "70"], "--a-min 70.0 exceeds --a-max 60.0"),
        (["--lambda", "0.05", "--a-max", "1e308"], "--a-max: a_max = 1e+308 is outside [-100.0, 100.0] %"),
        (["--lambda", "0.05", "--a-min=-inf"], "--a-min: a_min = -inf is not a finite number"),
        (["--lambda", "0.05", "--fault-time", "nan"], "--fault-time: fault_time = nan is not a finite number"),
        (["--lambda", "0.05", "--current-x", "inf"], "--current-x must be finite"),
        (["--lambda", "0.05", "--ic", "1,2"], "initial condition"),
    ],
)
def test_cli_reports_bad_input(argv, name, capsys):
    assert main(["simulate", "--law", "fourier", *argv]) != 0
    assert name in capsys.readouterr().err


def test_cli_takes_an_initial_condition_with_negative_numbers(capsys):
    from seacosim.cli import main

    # point A of section 4.4.2; argparse alone reads "-86,..." as an option (only --ic=-86,... worked)
    runs = []
    for ic in (["--ic", "-86,-19,1.5708"], ["--ic=-86,-19,1.5708"]):
        assert main(["simulate", "--law", "fourier", "--lambda", "0.05", *ic, "--tf", "10", "--json"]) == 0
        runs.append(json.loads(capsys.readouterr().out))
    assert runs[0] == runs[1]
    assert runs[0]["J_ISE"] == pytest.approx(10 * (86**2 + 19**2), rel=0.05)  # 10 s about 88 m away
    assert main(["simulate", "--law", "fourier", "--lambda", "0.05", "--ic", "-1e-3,-2,0", "--tf", "1"]) == 0


def test_cli_json_output():
    done = subprocess.run(
        [sys.executable, "-m", "seacosim.cli", "simulate", "--law", "fourier", "--lambda", "0.05",
         "--ic", "70.26,70.26,5.14", "--json"],
        capture_output=True, text=True, check=True,
    )
    result = json.loads(done.stdout)
    assert set(result) == {"J_ISE", "J_E", "J_Tot", "t_first", "t_stay", "R_f"}
    assert result["J_ISE"] == pytest.approx(3.788e6, rel=1e-3)
    assert result["J_Tot"] == pytest.approx(0.95 * result["J_ISE"] + 0.05 * result["J_E"])
    assert result["R_f"] == 5.0 and 0 < result["t_first"] <= result["t_stay"] < 1600


def test_a_coefficient_table_with_two_rows_for_one_lambda_is_refused(tmp_path, capsys):
    """Which row would win is not the user's choice to guess: refused by load_table, so by
    `sweep`, `run` and the FourierHoming FMU alike."""
    from seacosim.controllers.fourier_homing.coefficients import TABLE_B8, load_table

    lines = TABLE_B8.read_text().splitlines()
    row = next(line for line in lines if line.startswith("0.05,"))
    table = tmp_path / "twice.csv"
    table.write_text("\n".join(lines + [row.replace("0.05,", "0.0500000001,", 1)]) + "\n")
    with pytest.raises(ValueError, match="two rows for lambda 0.05"):
        load_table(table)
    assert main(["sweep", "--table", str(table), "--output", str(tmp_path / "sweep")]) == 2
    assert "two rows for lambda 0.05" in capsys.readouterr().err
    assert not (tmp_path / "sweep").exists()


def test_a_coefficient_table_larger_than_a_table_is_refused_unread(tmp_path):
    """A sparse 3 GB file took 24 GB of memory to parse: its size is checked first."""
    from seacosim.controllers.fourier_homing.coefficients import MAX_BYTES, load_table

    table = tmp_path / "huge.csv"
    with open(table, "wb") as f:
        f.truncate(3 << 30)
    with pytest.raises(ValueError, match=f"3221225472 bytes, more than the {MAX_BYTES}"):
        load_table(table)


@pytest.mark.parametrize("header, message", [
    ("lambda,b0,c1,b1,b2,c2,b3,c3,b4,c4,b5,c5", "its header names the columns lambda, b0, c1, b1"),
    ("lambda,b0,b1,c1,b2,c2,b3,c3,b4,c4,b5,c5,b6", "expected lambda, b0, b1, c1"),
])
def test_a_coefficient_table_is_read_by_its_column_names_not_positions(tmp_path, header, message):
    from seacosim.controllers.fourier_homing.coefficients import COLUMNS, TABLE_B8, load_table

    table = tmp_path / "table.csv"
    table.write_text(TABLE_B8.read_text().replace(",".join(COLUMNS), header))
    with pytest.raises(ValueError, match=message):
        load_table(table)
