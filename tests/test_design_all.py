"""The whole design as one job (`seacosim optimise --lambdas`): every lambda's GA a checkpointed
task on Dask, each done once, the same rows as sequential runs, a half-done lambda resumed."""

import numpy as np
import pytest

from seacosim.cli import main
from seacosim.controllers.fourier_homing.coefficients import load_table
from seacosim.orchestration.homing.design import GASettings, optimise
from seacosim.orchestration.homing.design_all import checkpoint_path, design_all, parse_lambdas

SETTINGS = GASettings(lam=0.0, population=4, generations=3, n_ics=2)
QUIET = {"progress": lambda _: None}


@pytest.mark.slow
def test_two_dask_workers_do_every_lambda_once_with_the_sequential_rows(tmp_path):
    from dask.distributed import Client, LocalCluster

    lambdas = [0.2, 0.5, 0.8]
    sequential = {lam: optimise(SETTINGS._replace(lam=lam), **QUIET) for lam in lambdas}
    folder = tmp_path / "checkpoints"
    folder.mkdir()
    # lambda 0.5 half done, as a killed worker leaves it: its task resumes from the checkpoint
    optimise(SETTINGS._replace(lam=0.5, generations=1), checkpoint=checkpoint_path(folder, 0.5), **QUIET)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        results = design_all(lambdas, settings=SETTINGS, folder=folder, pool=client.get_executor(), output=tmp_path / "table.csv")
    assert sorted(results) == lambdas
    table = load_table(tmp_path / "table.csv")
    assert sorted(table) == lambdas
    for lam, (theta, J, generations) in results.items():
        assert np.array_equal(theta, sequential[lam].theta) and J == sequential[lam].J_max  # bit for bit
        assert generations == sequential[lam].generations == 3
        assert table[lam] == pytest.approx(theta, rel=1e-11)  # the table holds 12 digits


def test_cli_design_writes_the_table_and_the_sweep(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["optimise", "--lambdas", "0.3:0.5:0.1", "--population", "4", "--generations", "2", "--ics", "2"]) == 0
    assert sorted(load_table(tmp_path / "coefficients.csv")) == [0.3, 0.4, 0.5]
    assert sorted(p.name for p in (tmp_path / "optimise_checkpoints").iterdir()) == \
        ["optimise_lambda_0.3.npz", "optimise_lambda_0.4.npz", "optimise_lambda_0.5.npz"]
    assert (tmp_path / "results" / "sweep" / "lambda_sweep.csv").is_file()
    assert "wrote 3 rows to coefficients.csv" in capsys.readouterr().out


@pytest.mark.parametrize("text, message", [("0.05:0.95:0", "step > 0"), ("0:0.5:0.1", "lie in (0, 1)"),
                                           ("0.2,0.2", "appears twice"), ("a:b:c", "expected first:last:step"),
                                           ("0.05:0.95:1e-9", "more than 1000 lambdas"),
                                           ("0.05:inf:0.1", "finite numbers"), ("0.1:0.5:nan", "finite numbers"),
                                           (",".join(["0.5"] * 2000), "more than 1000 lambdas")])
def test_bad_lambdas_are_refused_naming_the_option(text, message, capsys):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        parse_lambdas(text)
    assert main(["optimise", "--lambdas", text]) == 2
    assert "--lambdas" in capsys.readouterr().err


def test_the_papers_grid_is_nineteen_lambdas():
    assert parse_lambdas("0.05:0.95:0.05") == [round(0.05 * k, 6) for k in range(1, 20)]
