"""The GA design of the Fourier law (paper 1, eq. 22): elitism, seeding, checkpoints, the table
it writes and FourierHoming.fmu reading it."""

from pathlib import Path

import numpy as np
import pytest

from seacosim.controllers.fourier_homing.coefficients import load_table, theta_for_lambda, write_table
from seacosim.orchestration.homing.batch import simulate_batch
from seacosim.orchestration.homing.runs import CHI0_WORST
from seacosim.orchestration.homing.metrics import standardised_costs
from seacosim.orchestration.homing.design import GASettings, j_max, optimise, sample_initial_conditions


def test_initial_conditions_follow_section_4_1():
    ics = sample_initial_conditions(100, 2024)
    assert ics.shape == (100, 6) and np.all(ics[:, [1, 3, 4, 5]] == 0.0)
    assert 0 <= ics[:, 0].min() and ics[:, 0].max() <= 100 and 0 <= ics[:, 2].min() and ics[:, 2].max() <= 2 * np.pi
    assert np.array_equal(ics, sample_initial_conditions(100, 2024))


def test_j_max_is_the_worst_total_cost():
    ics = sample_initial_conditions(5, 1)
    theta = theta_for_lambda(0.5)
    out = simulate_batch("fourier", ics, theta)
    assert j_max(theta, 0.5, ics)[0] == pytest.approx(np.max(0.5 * out[:, 0] + 0.5 * out[:, 1]), rel=1e-12)


@pytest.mark.parametrize("lam", [0.05, 0.50, 0.95])
def test_seeded_with_table_b8_the_optimiser_never_ends_worse(lam):
    settings = GASettings(lam=lam, population=10, generations=3, n_ics=100)
    result = optimise(settings, seed_theta=theta_for_lambda(lam), progress=lambda _: None)
    J_ISE, J_E = simulate_batch("fourier", CHI0_WORST, result.theta)[0, :2]
    std = standardised_costs(J_ISE, J_E, lam)
    print(f"\nlambda {lam}: J_max seed {result.seed_J_max:.6g} -> {result.J_max:.6g}; from chi0w J_ISE(std) "
          f"{std['J_ISE_std']:.3f}, J_E(std) {std['J_E_std']:.3f}, J_Tot(std) {std['J_Tot_std']:.3f}")
    assert result.J_max <= result.seed_J_max


def test_from_random_theta_the_best_decreases_monotonically():
    result = optimise(GASettings(lam=0.5, population=12, generations=6, n_ics=10, seed=3), progress=lambda _: None)
    assert len(result.history) == 6
    assert all(b <= a for a, b in zip(result.history, result.history[1:]))
    assert result.history[-1] < result.history[0]


@pytest.mark.parametrize("seeded", [False, True])
def test_a_resumed_run_equals_an_uninterrupted_one(tmp_path, seeded):
    settings = GASettings(lam=0.5, population=8, generations=5, n_ics=8, seed=5)
    seed_theta = theta_for_lambda(0.5) if seeded else None
    whole = optimise(settings, seed_theta=seed_theta, progress=lambda _: None)
    checkpoint = tmp_path / "ga.npz"
    for generations in (1, 3, 5):  # killed after generation 1, then after 3, then run to the end
        resumed = optimise(settings._replace(generations=generations), seed_theta=seed_theta, checkpoint=checkpoint, progress=lambda _: None)
    assert resumed.history == whole.history and np.array_equal(resumed.theta, whole.theta)
    assert resumed.J_max == whole.J_max and resumed.generations == 5
    assert np.array_equal(resumed.seed_J_max, whole.seed_J_max, equal_nan=True)
    with pytest.raises(ValueError, match="belongs to another run"):
        optimise(settings._replace(lam=0.6), seed_theta=seed_theta, checkpoint=checkpoint, progress=lambda _: None)
    with pytest.raises(ValueError, match="belongs to another run"):
        optimise(settings, seed_theta=None if seeded else theta_for_lambda(0.5), checkpoint=checkpoint, progress=lambda _: None)


def test_a_checkpoint_is_plain_arrays_and_leaves_no_temporary_file(tmp_path):
    checkpoint = tmp_path / "ga.npz"
    optimise(GASettings(lam=0.5, population=4, generations=2, n_ics=3), checkpoint=checkpoint, progress=lambda _: None)
    assert [p.name for p in tmp_path.iterdir()] == ["ga.npz"]
    with np.load(checkpoint, allow_pickle=False) as arrays:
        assert arrays["X"].shape == (4, 11) and arrays["F"].shape == (4,) and int(arrays["generation"]) == 2
        assert len(arrays["history"]) == 2 and "PCG64" in str(arrays["rng_state"])


def _counting_map(calls):
    def map_fn(fn, jobs):
        calls.append(len(jobs))
        return map(fn, jobs)
    return map_fn


@pytest.mark.parametrize("settings, generations, rerun", [
    (GASettings(lam=0.5, population=4, generations=3, n_ics=3), 3, 3),
    # converged after 2 generations: asking for more does not restart it
    (GASettings(lam=0.5, population=4, generations=3, n_ics=3, tolerance=1.0, patience=1), 2, 10)],
    ids=["generations reached", "converged"])
def test_rerunning_a_finished_run_evaluates_nothing(tmp_path, settings, generations, rerun):
    checkpoint = tmp_path / "ga.npz"
    first = optimise(settings, checkpoint=checkpoint, progress=lambda _: None)
    assert first.generations == generations
    written = checkpoint.read_bytes()
    calls, messages = [], []
    again = optimise(settings._replace(generations=rerun), checkpoint=checkpoint, map_fn=_counting_map(calls),
                     progress=messages.append)
    assert calls == [] and messages == [] and checkpoint.read_bytes() == written
    assert again.history == first.history and np.array_equal(again.theta, first.theta)


def test_cli_generations_is_the_total_after_a_resume(tmp_path, monkeypatch, capsys):
    from seacosim.cli import main

    monkeypatch.chdir(tmp_path)  # the default checkpoint name, in the working directory
    run = ["optimise", "--lambda", "0.5", "--population", "4", "--ics", "3", "--generations"]
    assert main(run + ["2"]) == 0
    assert main(run + ["3"]) == 0
    out = capsys.readouterr().out
    assert [line.split(":")[0] for line in out.splitlines() if line.startswith("generation")] == [
        "generation 1", "generation 2", "generation 3"]
    assert main(run + ["3"]) == 0
    assert "generation" not in capsys.readouterr().out.replace("after 3 generations", "")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["coefficients.csv", "optimise_lambda_0.5.npz"]


class _Payload:
    """A pickle that, once loaded, creates `marker`: the foreign code a checkpoint must never run."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return open, (self.marker, "w")


@pytest.mark.parametrize("planted", ["a pickle", "a checkpoint with a pickled object array"])
def test_a_pickle_under_the_checkpoint_name_is_refused_and_never_run(tmp_path, monkeypatch, capsys,
                                                                     checkpoint_bytes, planted):
    import pickle

    from seacosim.cli import main

    marker = tmp_path / "the pickle ran"
    pickle.loads(pickle.dumps(_Payload(marker))).close()
    assert marker.is_file()  # the payload is live
    marker.unlink()
    monkeypatch.chdir(tmp_path)
    payload = np.array([_Payload(marker)], dtype=object)
    Path("optimise_lambda_0.5.npz").write_bytes(
        pickle.dumps(payload[0]) if planted == "a pickle" else _with_array(checkpoint_bytes, "X", payload))
    assert main(["optimise", "--lambda", "0.5", "--generations", "1", "--population", "4", "--ics", "3"]) == 2
    assert not marker.exists()
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and "optimise_lambda_0.5.npz" in error and "pickle" in error


@pytest.fixture(scope="module")
def checkpoint_bytes(tmp_path_factory):
    """A real checkpoint, as bytes, of the run that the tests below resume."""
    checkpoint = tmp_path_factory.mktemp("ckpt") / "ga.npz"
    optimise(GASettings(lam=0.5, population=4, generations=1, n_ics=3), checkpoint=checkpoint, progress=lambda _: None)
    return checkpoint.read_bytes()


def _foreign_npz():
    import io

    buffer = io.BytesIO()
    np.savez(buffer, X=np.zeros((4, 11)), F=np.zeros(4))
    return buffer.getvalue()


def _with_array(data, name, value, signed=True):
    """The checkpoint with array `name` replaced; `signed`: its digest made anew, as a writer that
    got the value wrong would, so that the checks of the values are what refuses it."""
    import io

    from seacosim.orchestration.homing.design import _digest

    buffer = io.BytesIO()
    with np.load(io.BytesIO(data), allow_pickle=False) as arrays:
        changed = {**arrays, name: value}
    if signed:
        changed["digest"] = np.array(_digest(changed))
    np.savez(buffer, **changed)
    return buffer.getvalue()


def _flip_a_bit_of(data, name):
    import io

    with np.load(io.BytesIO(data), allow_pickle=False) as arrays:
        at = data.index(arrays[name].tobytes()) + 3  # savez stores the arrays as they are
    return data[:at] + bytes([data[at] ^ 0x10]) + data[at + 1:]


DAMAGE = {
    "truncated": lambda good: good[:len(good) // 2],
    "random bytes": lambda good: np.random.default_rng(7).bytes(len(good)),
    "empty": lambda good: b"",
    "a bit flipped in the population": lambda good: _flip_a_bit_of(good, "X"),
    "an npz from something else": lambda good: _foreign_npz(),
    "a population of another size": lambda good: _with_array(good, "X", np.zeros((3, 11))),
    "a broken generator state": lambda good: _with_array(good, "rng_state", np.array('{"bit_generator": "MT19937"}')),
    "an array changed, its digest not": lambda good: _with_array(good, "F", np.zeros(4), signed=False),
    "seed J_max 1e308 without a seed": lambda good: _with_array(good, "seed_J_max", np.array(1e308)),
    "X nan": lambda good: _with_values(good, "X", np.nan),
    "X inf": lambda good: _with_values(good, "X", np.inf),
    "X 1e308": lambda good: _with_values(good, "X", 1e308),
    "F nan": lambda good: _with_values(good, "F", np.nan),
    "F -inf": lambda good: _with_values(good, "F", -np.inf),
    "F -5": lambda good: _with_values(good, "F", -5.0),
    "history nan": lambda good: _with_values(good, "history", np.nan),
    "an array declaring 1.5 GB": lambda good: _declaring(good, "X", (200_000_000,)),
}


def _with_values(data, name, value):
    """The checkpoint with the first entry of array `name` set to `value`."""
    import io

    with np.load(io.BytesIO(data), allow_pickle=False) as arrays:
        changed = arrays[name].copy()
    changed.flat[0] = value
    return _with_array(data, name, changed)


def _declaring(data, name, shape):
    """The checkpoint whose member `name` declares `shape` in its .npy header, its data unchanged."""
    import io
    import zipfile

    buffer = io.BytesIO()
    with zipfile.ZipFile(io.BytesIO(data)) as source, zipfile.ZipFile(buffer, "w") as copy:
        for info in source.infolist():
            member = source.read(info)
            if info.filename == f"{name}.npy":
                header = io.BytesIO()
                np.lib.format.write_array_header_1_0(header, {"descr": "<f8", "fortran_order": False, "shape": shape})
                member = header.getvalue() + member[len(header.getvalue()):]
            copy.writestr(info, member)
    return buffer.getvalue()


@pytest.mark.parametrize("damage", DAMAGE)
def test_a_damaged_or_foreign_checkpoint_is_refused_with_exit_2(tmp_path, capsys, checkpoint_bytes, damage):
    from seacosim.cli import main

    checkpoint = tmp_path / "ga.npz"
    checkpoint.write_bytes(DAMAGE[damage](checkpoint_bytes))
    written = checkpoint.read_bytes()
    assert main(["optimise", "--lambda", "0.5", "--generations", "2", "--population", "4", "--ics", "3",
                 "--checkpoint", str(checkpoint), "--output", str(tmp_path / "c.csv")]) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and str(checkpoint) in error and "not a seacosim optimise checkpoint" in error
    assert checkpoint.read_bytes() == written and not (tmp_path / "c.csv").exists()


def test_the_undamaged_checkpoint_resumes(tmp_path, checkpoint_bytes):
    """The control of the test above: its checkpoint is good before the damage."""
    checkpoint = tmp_path / "ga.npz"
    checkpoint.write_bytes(checkpoint_bytes)
    result = optimise(GASettings(lam=0.5, population=4, generations=2, n_ics=3), checkpoint=checkpoint,
                      progress=lambda _: None)
    assert result.generations == 2


def test_cli_lambdas_that_round_alike_keep_checkpoints_and_rows_of_their_own(tmp_path, monkeypatch, capsys):
    from seacosim.cli import main

    monkeypatch.chdir(tmp_path)
    for lam in ("0.123", "0.124"):
        assert main(["optimise", "--lambda", lam, "--generations", "1", "--population", "4", "--ics", "3"]) == 0
        assert f"wrote lambda {lam} to coefficients.csv" in capsys.readouterr().out
    with np.load("optimise_lambda_0.123.npz") as a, np.load("optimise_lambda_0.124.npz") as b:
        assert '"lam": 0.123,' in str(a["settings"]) and '"lam": 0.124,' in str(b["settings"])
    assert sorted(load_table("coefficients.csv")) == [0.123, 0.124]


@pytest.mark.parametrize("option, value", [("--generations", "0"), ("--generations", "-3"), ("--population", "1"),
                                           ("--lambda", "0"), ("--lambda", "1.5"), ("--lambda", "-0.5"),
                                           ("--lambda", "nan"), ("--ics", "0"), ("--tolerance", "-1"),
                                           ("--seed-theta", "1,x"), ("--population", "100000000"),
                                           ("--ics", "1000000")])
def test_cli_refuses_a_bad_option_before_computing(tmp_path, monkeypatch, capsys, option, value):
    from seacosim.cli import main
    from seacosim.orchestration.homing import design

    def no_computation(*args, **kwargs):
        raise AssertionError("optimise ran")

    monkeypatch.setattr(design, "optimise", no_computation)
    monkeypatch.chdir(tmp_path)
    args = {"--lambda": "0.5", "--generations": "2", "--population": "4", "--ics": "3", option: value}
    assert main(["optimise", *(word for pair in args.items() for word in pair)]) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and option in error
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_fourier_fmu_reads_a_written_coefficient_table(tmp_path, fmu_dir):
    from seacosim.orchestration.homing.results import run_homing_system

    theta = theta_for_lambda(0.5) * np.linspace(0.97, 1.03, 11)
    table = tmp_path / "theta.csv"
    write_table(table, {0.42: theta}, comment="test")
    assert load_table(table)[0.42] == pytest.approx(theta, rel=1e-6)
    cosim = run_homing_system("medusa_fourier", sets=[f"Controller.coefficients_file={table}", "Controller.lambda=0.42"],
                              fmu_dir=fmu_dir)
    batch = simulate_batch("fourier", CHI0_WORST, load_table(table)[0.42])[0]
    assert cosim["J_ISE"] == pytest.approx(batch[0], rel=1e-9) and cosim["J_E"] == pytest.approx(batch[1], rel=1e-9)


def test_cli_optimise_writes_a_table(tmp_path):
    from seacosim.cli import main

    output = tmp_path / "coefficients.csv"
    assert main(["optimise", "--lambda", "0.5", "--generations", "1", "--population", "4", "--ics", "3",
                 "--seed-theta", "b8", "--checkpoint", str(tmp_path / "c.ckpt"), "--output", str(output)]) == 0
    assert list(load_table(output)) == [0.5]
    assert main(["optimise", "--lambda", "0.5", "--seed-theta", "1,2,3"]) == 2
