"""The `seacosim` command line."""

import argparse
import json
import math
import os
import re
import sys
from importlib import metadata
from pathlib import Path

from seacosim.controllers.fourier_homing.coefficients import TABLE_B8
from seacosim import interrupts, progress
from seacosim.outputs import PLOT_SUFFIXES, output_path
from seacosim.parameters import checked
from seacosim.conventions import FAILED_PORT, FAILED_STARBOARD, MAX_STEPS, MAX_SUBSTEPS
from seacosim.fmus.medusa_plant.model import MedusaParams, PlantConditions
from seacosim.orchestration import os_real_time
from seacosim.orchestration.homing.closed_loop import HomingSetup

FAILED = {"starboard": FAILED_STARBOARD, "port": FAILED_PORT}
DEFAULT_FMUS = "build/fmus"
FMUS_HELP = ("folder of built FMUs, for component sources not found beside the system (default build/fmus; "
             "FMI 3.0 ones in its name + 3, build/fmus3)")


def setup_from_args(args):
    """HomingSetup from --dt/--tf/... ; ValueError naming the bad option."""
    if not args.dt > 0:
        raise ValueError(f"dT (--dt) must be > 0, got {args.dt}")
    if not math.isfinite(args.tf):
        raise ValueError(f"T_f (--tf) must be finite, got {args.tf}")
    if not 1 <= args.substeps <= MAX_SUBSTEPS:
        raise ValueError(f"--substeps must lie in [1, {MAX_SUBSTEPS}], got {args.substeps}")
    if not args.tf / args.dt <= MAX_STEPS:
        raise ValueError(f"T_f / dT (--tf {args.tf} / --dt {args.dt}) is more than 1e9 steps")  # MAX_STEPS
    n_steps = round(args.tf / args.dt)
    if n_steps < 1 or abs(n_steps * args.dt - args.tf) > 1e-9 * max(1.0, args.tf):
        raise ValueError(f"T_f (--tf {args.tf}) must be a positive multiple of dT (--dt {args.dt})")
    conditions = checked(PlantConditions(substeps=args.substeps, failed_thruster=FAILED[args.failed],
                                         fault_time=args.fault_time, current_x=args.current_x,
                                         current_y=args.current_y), {"fault_time": "--fault-time"})
    for option in ("current_x", "current_y", "R_f"):
        if not math.isfinite(getattr(args, option)):
            raise ValueError(f"--{option.replace('_', '-')} must be finite, got {getattr(args, option)}")
    return HomingSetup(dT=args.dt, n_steps=n_steps, conditions=conditions, R_f=args.R_f)


def cmd_simulate(args):
    from seacosim.orchestration.homing.batch import simulate_batch
    from seacosim.orchestration.homing.laws import law_coefficients
    from seacosim.orchestration.homing.runs import parse_initial_condition, simulate_one, summary

    setup = setup_from_args(args)
    if args.lam is not None and not 0.0 <= args.lam <= 1.0:
        raise ValueError(f"--lambda must lie in [0, 1], got {args.lam}")
    plant = checked(MedusaParams(a_min=args.a_min, a_max=args.a_max), {"a_min": "--a-min", "a_max": "--a-max"})
    if plant.a_min > plant.a_max:
        raise ValueError(f"--a-min {plant.a_min} exceeds --a-max {plant.a_max}")
    ic = parse_initial_condition(args.ic)
    coeffs = law_coefficients(args.law, args.lam)
    if args.engine == "batch":
        costs = simulate_batch(args.law, ic, coeffs, setup=setup, plant=plant)[0]
    else:
        costs, _ = simulate_one(args.law, ic, coeffs, setup=setup, plant=plant, record=False)
    result = summary(costs, setup, args.lam)
    if args.json:
        print_json(result)
    else:
        print(f"law {args.law}" + (f", lambda {args.lam:g}" if args.lam is not None else "") + f", chi0 {ic}")
        for key in ("J_ISE", "J_E", "J_Tot"):
            if result[key] is not None:
                print(f"  {key:6s} {result[key]:.6g}")
        for key, what in (("t_first", "first entry"), ("t_stay", "entry to stay")):
            value = "never" if result[key] is None else f"{result[key]:.1f} s"
            print(f"  {key:6s} {value} ({what}, R_f = {setup.R_f:g} m)")
    return 0


def print_json(result):
    """One JSON object on stdout; a NaN or infinite value is an error, never printed as JSON
    that other parsers refuse."""
    try:
        print(json.dumps(result, allow_nan=False))
    except ValueError:
        bad = [k for k, v in result.items() if isinstance(v, float) and not math.isfinite(v)]
        raise ValueError(f"the result is not finite: {', '.join(bad) or 'a nested value'}") from None


def cmd_demo(args):
    # before the imports: the batch engine's imports numba (seconds)
    progress.say("building the FMUs into build/fmus, then co-simulating medusa_fourier, then the batch engine's table")
    from seacosim.components import COMPONENTS
    from seacosim.fmu_build import build_fmu
    from seacosim.orchestration.cosim import DEFAULT_FMUS
    from seacosim.orchestration.homing.demo import run_demo

    for name in COMPONENTS:  # the FMUs of the co-simulation, FMI 2.0
        print(f"built {build_fmu(name, output=DEFAULT_FMUS)}", flush=True)
    run_demo(args.output, fmu_dir=DEFAULT_FMUS)
    return 0


def cmd_lut(args):
    import numpy as np

    from seacosim.controllers.tortuga_steering import lut
    from seacosim.fmus.tortuga_allocation.model import TortugaParams

    if not 0 < args.step_deg <= 10:
        raise ValueError(f"--step-deg must lie in (0, 10], got {args.step_deg}")
    output_path(args.output, "--output", (".npz",))  # before the search, not after; numpy would add .npz
    from seacosim.controllers.tortuga_steering.lut_search import generate  # compiles with numba

    table = generate(args.step_deg, p=TortugaParams())
    lut.save(args.output, table)
    gains = Path(args.output).with_suffix(".gains.csv")
    lut.write_gain_table(gains, table)
    columns, rows = lut.gain_table(table)
    print(" ".join(f"{c:>12s}" for c in columns))
    for row in rows:
        print(" ".join(f"{v:12.1f}" for v in row))
    for cell in table["filled"]:
        print(f"cell {cell}")
    print(f"mean gain {np.nanmean(table['gain']) * 100:.1f} % (paper 2's measure; linear-programme reference "
          f"{np.nanmean(table['lp_gain']) * 100:.1f} %); wrote {args.output} and {gains}")
    return 0


def cmd_tortuga_identify(args):
    from seacosim.fmus.tortuga_allocation.model import TortugaParams
    from seacosim.orchestration.tortuga import identify

    readings = args.readings.split(",")
    unknown = sorted(set(readings) - set(identify.READINGS))
    if unknown:
        raise ValueError(f"--readings: unknown {', '.join(unknown)}; known: {', '.join(identify.READINGS)}")
    if not 1.0 <= args.step_deg <= 10.0:
        raise ValueError(f"--step-deg must lie in [1, 10], got {args.step_deg}")
    if not 1.0 <= args.check_step_deg <= 10.0:
        raise ValueError(f"--check-step-deg must lie in [1, 10], got {args.check_step_deg}")
    if args.maxiter < 0:
        raise ValueError(f"--maxiter must be >= 0 (0: only the final check), got {args.maxiter}")
    output_path(args.output, "--output")
    checks = {}
    for reading in readings:
        print(f"fitting with the {reading} gain on a {args.step_deg:g}-degree grid ...", flush=True)
        found = identify.fit(reading, TortugaParams(), args.step_deg, args.maxiter)
        check = args.check_step_deg
        res = identify.residuals(found.params, reading, check)  # the final check
        checks[reading] = (identify.objective(res), found, res)
        # a coarse grid's optimum may be worse on the check's finer grid than where it started
        start = found._replace(params=TortugaParams(rho_reading=found.params.rho_reading))
        start_res = identify.residuals(start.params, reading, check)
        if identify.objective(start_res) <= checks[reading][0]:
            print(f"{reading}: the fit scores {checks[reading][0]:.2f} at {check:g} deg, its start "
                  f"{identify.objective(start_res):.2f}: the start is kept")
            checks[reading] = (identify.objective(start_res), start, start_res)
            found = start
        print(f"{reading}: objective at {check:g} deg {checks[reading][0]:.2f} after {found.evaluations} evaluations; "
              + ", ".join(f"{name} {getattr(found.params, name):.4g}" for name in identify.FITTED))
        print("\n".join(identify.report(res)), flush=True)
    best = min(checks, key=lambda reading: checks[reading][0])
    identify.write(args.output, checks[best][1], checks[best][2])
    print(f"best reading: {best} (objective {checks[best][0]:.2f} at {args.check_step_deg:g} deg); wrote {args.output}")
    return 0


def cmd_optimise(args):
    import numpy as np

    # the options are checked before anything is computed: a bad one costs no GA time
    if args.lambdas is not None:
        return _optimise_all(args)
    if not 0.0 < args.lam < 1.0:
        raise ValueError(f"--lambda must lie in (0, 1), got {args.lam}")
    _check_ga_options(args)
    from seacosim.controllers.fourier_homing.coefficients import load_table, theta_for_lambda, write_table
    from seacosim.orchestration.executor import executor
    from seacosim.orchestration.homing.design import optimise
    from seacosim.orchestration.homing.design_all import checkpoint_path

    settings = _ga_settings(args, args.lam)
    seed = None
    if args.seed_theta == "b8":
        seed = theta_for_lambda(args.lam)
    elif args.seed_theta:
        try:
            seed = np.array([float(v) for v in args.seed_theta.split(",")])
        except ValueError as error:
            raise ValueError(f"--seed-theta: {error}") from None
        if seed.shape != (11,):
            raise ValueError(f"--seed-theta takes 11 numbers b0,b1,c1,...,b5,c5 (or b8), got {seed.size}")
        if not np.all(np.isfinite(seed)):
            raise ValueError(f"--seed-theta: every number must be finite, got {args.seed_theta}")
    # lambda as repr writes it, the shortest text that reads back as the same float: 0.123 and
    # 0.124 get checkpoints of their own
    checkpoint = output_path(args.checkpoint or checkpoint_path(".", args.lam), "--checkpoint")
    output_path(args.output, "--output")
    if args.scheduler:
        with executor(args.scheduler) as pool:
            result = optimise(settings, seed_theta=seed, checkpoint=checkpoint, map_fn=pool.map)
    else:  # the batch engine's threads already use every core
        result = optimise(settings, seed_theta=seed, checkpoint=checkpoint)
    rows = load_table(args.output) if Path(args.output).is_file() else {}
    rows[round(args.lam, 6)] = result.theta  # load_table's key for this lambda: a rerun replaces its row
    write_table(args.output, rows, comment=f"Fourier homing coefficients optimised by `seacosim optimise` (GA, "
                f"population {settings.population}, {result.generations} generations, {settings.n_ics} initial conditions)")
    print(f"J_max {result.J_max:.6g}" + (f" (seed {result.seed_J_max:.6g})" if seed is not None else "")
          + f" after {result.generations} generations; wrote lambda {args.lam!r} to {args.output}")
    return 0


MAX_POPULATION, MAX_ICS = 100_000, 100_000  # 1e8 took 19 GB before its first generation


def _check_ga_options(args):
    if args.generations < 1:
        raise ValueError(f"--generations must be >= 1 (all generations, a resumed checkpoint's included), "
                         f"got {args.generations}")
    if args.population < 2:
        raise ValueError(f"--population must be >= 2 (tournament selection and crossover take pairs), "
                         f"got {args.population}")
    if args.ics < 1:
        raise ValueError(f"--ics must be >= 1, got {args.ics}")
    if args.population > MAX_POPULATION or args.ics > MAX_ICS:  # a generation is population x ics loops
        raise ValueError(f"--population (at most {MAX_POPULATION}) and --ics (at most {MAX_ICS}): got "
                         f"{args.population} and {args.ics}; the paper's are 200 and 100")
    if not 0.0 <= args.tolerance < math.inf:
        raise ValueError(f"--tolerance must be finite and >= 0, got {args.tolerance}")


def _ga_settings(args, lam):
    from seacosim.orchestration.homing.design import GASettings

    return GASettings(lam=lam, population=args.population, generations=args.generations, tolerance=args.tolerance,
                      n_ics=args.ics)


def _optimise_all(args):
    """--lambdas: every lambda's GA as a task, one table, then the sweep of that table."""
    from seacosim.orchestration.executor import executor, sweep
    from seacosim.orchestration.homing.design_all import design_all, parse_lambdas
    from seacosim.orchestration.homing.sweep import lambda_sweep, write_sweep

    lambdas = parse_lambdas(args.lambdas)
    _check_ga_options(args)
    if args.seed_theta not in (None, "b8"):
        raise ValueError("--seed-theta with --lambdas: only b8 (each lambda's Table B.8 row)")
    if args.checkpoint:
        raise ValueError("--checkpoint names one lambda's file; with --lambdas use --checkpoint-dir")
    if args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    output_path(args.output, "--output")
    with executor(args.scheduler, workers=args.workers) as pool:
        results = design_all(lambdas, settings=_ga_settings(args, lambdas[0]), folder=args.checkpoint_dir, pool=pool,
                             seed_b8=args.seed_theta == "b8", output=args.output)
        for lam, (_, J, generations) in sorted(results.items()):
            print(f"lambda {lam!r}: J_max {J:.6g} after {generations} generations")
        rows = lambda_sweep(args.output, lambda fn, points: sweep(fn, points, pool, "lambda sweep"))
    folder = write_sweep(rows, args.sweep_output, args.output)
    print(f"wrote {len(results)} rows to {args.output} and the sweep to {folder}")
    return 0


def cmd_sweep(args):
    from seacosim.orchestration.executor import executor, sweep
    from seacosim.orchestration.homing.sweep import lambda_sweep, write_sweep

    with executor(args.scheduler) as pool:
        rows = lambda_sweep(args.table, lambda fn, points: sweep(fn, points, pool, "lambda sweep"))
    folder = write_sweep(rows, args.output, args.table)
    print(f"{'lambda':>6s} {'J_ISE std':>10s} {'J_E std':>8s} {'J_Tot std':>10s} {'IF_ISE':>7s} {'IF_E':>6s} {'IF_Tot':>7s}")
    for r in rows:
        print(f"{r['lambda']:6.2f} {r['J_ISE_std']:10.3f} {r['J_E_std']:8.3f} {r['J_Tot_std']:10.3f} "
              f"{r['IF_ISE']:7.2f} {r['IF_E']:6.2f} {r['IF_Tot']:7.2f}")
    print(f"wrote {folder}/lambda_sweep.csv, pareto_front.png, improvement_factors.png, control_action.png")
    return 0


def cmd_compare_mpc(args):
    import csv

    from seacosim.orchestration.homing.results import run_homing_system

    rows = []
    from seacosim.controllers.fourier_homing.coefficients import theta_for_lambda

    try:
        lambdas = [float(v) for v in args.lambdas.split(",")]
    except ValueError:
        raise ValueError(f"--lambdas {args.lambdas!r}: expected comma-separated numbers") from None
    if not all(0.0 <= lam <= 1.0 for lam in lambdas):
        raise ValueError(f"--lambdas must lie in [0, 1], got {args.lambdas}")
    for lam in lambdas:  # the Fourier leg needs Table B.8's row: refused now, not after the MPC runs
        theta_for_lambda(lam)
    output_path(args.output, "--output")
    for lam in lambdas:
        for law, system in (("MPC", "medusa_mpc"), ("Fourier (Table B.8)", "medusa_fourier")):
            metrics = run_homing_system(system, sets=[f"Controller.lambda={lam}"], stop_time=args.stop_time,
                                        fmu_dir=args.fmus)
            minutes = None if metrics["t_stay"] is None else metrics["t_stay"] / 60.0
            rows.append({"lambda": lam, "law": law, "time_min": minutes, "J_ISE": metrics["J_ISE"], "J_E": metrics["J_E"]})
            print(f"lambda {lam:.2f} {law:20s} time to stay inside R_f = 5 m: "
                  f"{'never' if minutes is None else f'{minutes:.2f} min'}, J_ISE {metrics['J_ISE']:.4g} m^2 s, "
                  f"J_E {metrics['J_E']:.4g} J", flush=True)
    Path(args.output).parent.mkdir(parents=True, exist_ok=True)
    with open(args.output, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print(f"wrote {args.output}")
    return 0


def cmd_build(args):
    from seacosim.fmu_build import run

    run(args, args.parser)
    return 0


def cmd_validate(args):
    from fmpy.validation import validate_fmu

    from seacosim.orchestration.algorithms import resolution_order
    from seacosim.orchestration.instance import RunError
    from seacosim.orchestration.master import check_initialisation, step_count
    from seacosim.orchestration.shipped import SYSTEMS, resolve_system
    from seacosim.orchestration.system import SystemFileError, open_system
    from seacosim.fmu_folders import fmi3_folder
    from seacosim.orchestration.workdirs import check_archive

    fmus = [*sorted(Path(args.fmus).glob("*.fmu")), *sorted(fmi3_folder(args.fmus).glob("*.fmu"))]
    targets = args.paths or [*fmus, *SYSTEMS]
    failures = 0
    for target in targets:
        path = Path(target)
        if path.suffix == ".fmu":
            try:  # what the master would refuse to extract, before fmpy reads it
                check_archive(path, SystemFileError, "FMU") if path.is_file() else None
                problems = validate_fmu(str(path)) if path.is_file() else [f"file not found: {path}"]
            except SystemFileError as error:
                problems = [str(error)]
        else:
            try:
                with open_system(resolve_system(target), args.fmus) as system:
                    resolution_order(system)
                    if system.stop_time is not None and system.step_size is not None:  # as `run` would
                        step_count(system.name, system.start_time, system.stop_time, system.step_size)
                    check_initialisation(system)  # the FMUs' own checks of the parameters, as `run` meets them
                problems = []
                for warning in system.warnings:
                    print(f"{target}: warning: {warning}")
            except (SystemFileError, RunError) as error:
                problems = [str(error)]
        failures += bool(problems)
        print(f"{target}: " + ("OK" if not problems else "\n  ".join(["problems:", *problems])))
    return 1 if failures else 0


def cmd_run(args):
    from seacosim.orchestration.cosim import run_system

    _check_evaluation(args)
    run = run_system(args.system, sets=args.set, algorithm=args.algorithm, stop_time=args.stop_time, output=args.output,
                     step_size=args.step_size, fmu_dir=args.fmus, scenario=args.scenario, plot=args.plot)
    result = _evaluation(args)(run)
    if args.json:
        print_json(result)
        return 0
    _print_metrics(result)
    return 0


def _check_evaluation(args):
    """--R-f, --output and --plot of `run` and `hil`, checked before any work."""
    if not 0.0 < args.R_f < math.inf:
        raise ValueError(f"--R-f must be > 0 and finite, got {args.R_f}")
    output_path(args.output, "--output")
    output_path(args.plot, "--plot", PLOT_SUFFIXES)


def _evaluation(args):
    """What `run` and `hil` say of a run (`cosim.RunResult`): a Tortuga system's metrics, else a
    MEDUSA system's (or the final time), with --plot's figure."""
    from seacosim.orchestration.homing import results as homing_results
    from seacosim.orchestration.tortuga import results as tortuga_results

    return lambda run: tortuga_results.evaluate(run, args.plot) or homing_results.evaluate(run, args.plot, args.R_f)


ZERO = 1e-12  # a printed metric smaller than this in magnitude is 0 at the precision it has


def _print_metrics(result):
    for event in result.pop("events", []):
        print(f"  event at t = {event['time']:g} s: {event['action']} {event['component']}.{event['variable']}"
              + ("" if event["value"] is None else f" = {event['value']:g}"))
    for key, value in result.items():
        if isinstance(value, float) and abs(value) < ZERO:  # rounding's residue (a gain of -8.9e-16) reads 0
            value = 0.0
        print(f"  {key:8s} {'never' if value is None and key.startswith('t_') else value}")


def cmd_hil(args):
    from seacosim.orchestration.hil import run_hil

    _check_evaluation(args)
    granted = _claim_real_time(args)
    _, _, report = run_hil(args.system, remotes=args.remote, factor=args.real_time_factor, scenario=args.scenario,
                           output=args.output, stop_time=args.stop_time, step_size=args.step_size, sets=args.set,
                           fmu_dir=args.fmus, descriptions=args.dcpx, mode=args.op_mode,
                           hard_real_time=args.hard_real_time, catch_up=args.catch_up, deadline=args.deadline,
                           max_lost=args.max_lost, max_failsafe_steps=args.max_failsafe_steps,
                           evaluate=_evaluation(args), plot=args.plot)
    report["os_real_time"] = granted
    if args.json:
        print_json(report)
        return 0
    metrics = dict(report["metrics"])
    metrics.pop("events", None)  # listed below
    _print_metrics(metrics)
    late = report["lateness_ms"]
    print(f"  real-time factor {report['real_time_factor']:.4f} (target {report['real_time_factor_target']:g}), "
          f"{report['steps']} steps, step-start lateness p50 {late['p50']:.3f} ms, p99 {late['p99']:.3f} ms, "
          f"max {late['max']:.3f} ms, {report['overruns']} overruns, {report['skipped_periods']} periods skipped "
          f"(--catch-up {report['catch_up']}); DCP slaves in {report['op_mode']}")
    if granted:
        print(f"  operating system: {os_real_time.summary(granted)}")
    for name, link in report["links"].items():
        print(f"  link {name}: sent {link['sent']}, received {link['received']}, late {link['late']}, "
              f"stale {link['slave_stale']}, lost {link['lost']}, malformed {link['malformed'] + link['slave_malformed']}, "
              f"held steps {link['held_steps']}, fail-safe steps {link['failsafe_steps']}, resyncs {link['resyncs']}; "
              f"misses {link['misses']}"
              + (f" (each in {Path(args.output).with_suffix('.misses.csv')})" if args.output else ""))
    for event in report["events"]:
        print(f"  event at t = {event['time']:g} s: {event['action']} {event['component']}.{event['variable']}")
    return 0


def cmd_serve(args):
    from seacosim.orchestration.serve import describe, serve

    if args.describe:
        output_path(args.describe, "--describe")
        describe(args.target, args.listen, args.fmus, args.describe)
        print(f"wrote {args.describe}")
        return 0
    serve(args.target, args.listen, args.fmus, args.master, _claim_real_time(args))
    return 0


def _claim_real_time(args):
    """--rt-priority, --cpus and --lock-memory of `hil` and `serve`: checked, then asked of the OS
    (`os_real_time`); what it granted, for the report."""
    cpus = os_real_time.check(args.rt_priority, args.cpus)
    return os_real_time.claim(args.rt_priority, cpus, args.lock_memory)


def _add_real_time_os(parser):
    parser.add_argument("--rt-priority", type=int, metavar="1-99",
                        help="run under SCHED_FIFO at this priority, ahead of every normal process (where the OS "
                             "permits: root or CAP_SYS_NICE; reported either way)")
    parser.add_argument("--cpus", metavar="LIST", help="keep the process on these CPUs, e.g. 1 or 0,2-3")
    parser.add_argument("--lock-memory", action="store_true",
                        help="lock the process's memory in RAM (mlockall), so no page fault waits on the disk")


class _Help(argparse.HelpFormatter):
    """Each option's default after its help, unless the help says it or there is none."""

    def _get_help_string(self, action):
        text = action.help or ""
        if text and "default" not in text and action.option_strings and \
                action.default not in (None, False, [], argparse.SUPPRESS):
            text += " (default %(default)s)"
        return text


class _Parser(argparse.ArgumentParser):
    """argparse takes any argument that starts with '-' and is not one negative number for an
    option, so `--ic -86,-19,1.5708` failed; a list of numbers is a value here too. Subparsers
    are made by this class as well, and say each option's default."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", _Help)
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"^-\.?\d[\d.eE+\-,]*$")


def _add_simulate(sub):
    sim = sub.add_parser("simulate", help="one MEDUSA homing run from an initial condition")
    sim.add_argument("--law", choices=("fourier", "switching"), required=True,
                     help="the homing law: the Fourier series of Table B.8 (with --lambda) or the switching law")
    sim.add_argument("--lambda", dest="lam", type=float, help="weighting factor: Table B.8 row (fourier); J_Tot weight")
    sim.add_argument("--ic", default="70.26,70.26,5.14", help="x,y,psi[,u,v,r] in m, rad, m/s, rad/s (default chi0w)")
    sim.add_argument("--tf", type=float, default=1600.0, help="final time T_f in s (default 1600)")
    sim.add_argument("--dt", type=float, default=0.1, help="sampling period dT in s (default 0.1)")
    sim.add_argument("--substeps", type=int, default=1, help="Euler sub-steps of the plant per dT")
    sim.add_argument("--current-x", type=float, default=0.0, help="constant current along x in m/s")
    sim.add_argument("--current-y", type=float, default=0.0, help="constant current along y in m/s")
    sim.add_argument("--failed", choices=sorted(FAILED), default="starboard", help="failed stern thruster")
    sim.add_argument("--fault-time", type=float, default=0.0, help="time the thruster fails in s")
    sim.add_argument("--R-f", dest="R_f", type=float, default=5.0, help="radius of the recovery area in m")
    sim.add_argument("--a-min", type=float, default=-60.0, help="lower command bound in percent")
    sim.add_argument("--a-max", type=float, default=60.0, help="upper command bound in percent")
    sim.add_argument("--engine", choices=("reference", "batch"), default="reference",
                     help="plain-Python reference path (fast to start) or the numba batch engine")
    sim.add_argument("--json", action="store_true", help="print one JSON object")
    sim.set_defaults(func=cmd_simulate)


def _add_demo(sub):
    demo = sub.add_parser("demo", help="the main job: build the FMUs, co-simulate homing from chi0w, metrics and plots")
    demo.add_argument("--output", default="results", help="folder for the results (default results/)")
    demo.set_defaults(func=cmd_demo)


def _add_lut(sub):
    lut_cmd = sub.add_parser("lut", help="Tortuga: brute-force steering LUT and its gain table")
    lut_cmd.add_argument("--step-deg", type=float, default=1.0, help="grid step of alpha_i in deg (default 1)")
    lut_cmd.add_argument("--output", default="tortuga_lut.npz", help="LUT file (.npz; default in the working directory)")
    lut_cmd.set_defaults(func=cmd_lut)


def _add_tortuga_identify(sub):
    ident = sub.add_parser("tortuga-identify", help="fit the unknown Tortuga data to paper 2's Tables 1 and 2")
    ident.add_argument("--readings", default=",".join(("paper:physical", "paper:eq9", "paper:eq9-minus",
                                                       "linear_programme:physical", "linear_programme:eq9")),
                       help="readings GAIN:RHO to fit, comma-separated (GAIN paper or linear_programme; RHO physical, "
                            "eq9 or eq9-minus)")
    ident.add_argument("--step-deg", type=float, default=3.0, help="brute-force grid during the fit (default 3 deg)")
    ident.add_argument("--check-step-deg", type=float, default=1.0,
                       help="grid of the final check of the fit and of its start (default 1 deg, the LUT's)")
    ident.add_argument("--maxiter", type=int, default=60, help="Nelder-Mead iterations per reading")
    ident.add_argument("--output", default="tortuga_identified.json", help="the parameter set and its residuals")
    ident.set_defaults(func=cmd_tortuga_identify)


def _add_optimise(sub):
    opt = sub.add_parser("optimise", help="GA min-max design of the Fourier law (paper 1, eq. 22), one lambda or all")
    which = opt.add_mutually_exclusive_group(required=True)
    which.add_argument("--lambda", dest="lam", type=float, help="weighting factor lambda in (0, 1)")
    which.add_argument("--lambdas", help="every lambda first:last:step (e.g. 0.05:0.95:0.05) or a list, each an "
                                         "independent checkpointed task; then the sweep of the table they make")
    opt.add_argument("--generations", type=int, default=1000,
                     help="at most this many generations in all, a resumed checkpoint's included (default 1000)")
    opt.add_argument("--population", type=int, default=200, help="population size, at least 2 (default 200)")
    opt.add_argument("--tolerance", type=float, default=1e-4, help="stop when the best J_max improves less (relative)")
    opt.add_argument("--ics", type=int, default=100, help="Monte-Carlo initial conditions (default 100)")
    opt.add_argument("--seed-theta", help="11 numbers b0,b1,c1,...,c5, or b8 for Table B.8's row for lambda")
    opt.add_argument("--checkpoint", help="checkpoint file (.npz), written each generation and resumed from "
                                          "(default optimise_lambda_LAMBDA.npz in the working directory)")
    opt.add_argument("--output", default="coefficients.csv", help="coefficient table (Table B.8 format) to write")
    opt.add_argument("--scheduler", help="Dask scheduler address tcp://host:port (default: this machine)")
    opt.add_argument("--checkpoint-dir", default="optimise_checkpoints",
                     help="with --lambdas: the folder of the lambdas' checkpoints, seen by every worker")
    opt.add_argument("--workers", type=int, default=1,
                     help="with --lambdas and no --scheduler: local processes (default 1: the batch engine "
                          "already uses every core)")
    opt.add_argument("--sweep-output", default="results/sweep", help="with --lambdas: the sweep's folder")
    opt.set_defaults(func=cmd_optimise)


def _add_sweep(sub):
    sw = sub.add_parser("sweep", help="lambda sweep of a coefficient table from chi0w: Table 3, Figs. 5a, 5b, 6")
    sw.add_argument("--table", default=str(TABLE_B8), help="coefficient table (default Table B.8)")
    sw.add_argument("--output", default="results/sweep", help="folder for the table and plots")
    sw.add_argument("--scheduler", help="Dask scheduler address tcp://host:port (default: local processes)")
    sw.set_defaults(func=cmd_sweep)


def _add_compare_mpc(sub):
    cmp_ = sub.add_parser("compare-mpc", help="MPC against the Fourier law from chi0w, like paper 1's Table 4")
    cmp_.add_argument("--lambdas", default="0.05,0.5,0.95", help="comma-separated weighting factors")
    cmp_.add_argument("--stop-time", type=float, default=1600.0, help="T_f in s (default 1600)")
    cmp_.add_argument("--output", default="results/table4.csv", help="CSV of the comparison")
    cmp_.add_argument("--fmus", default=DEFAULT_FMUS, help=FMUS_HELP)
    cmp_.set_defaults(func=cmd_compare_mpc)


def _add_build(sub):
    build = sub.add_parser("build", help="build the FMUs: FMI 2.0 into build/fmus/, FMI 3.0 into build/fmus3/")
    from seacosim import fmu_build  # its options are the build's own

    fmu_build.add_arguments(build)
    build.set_defaults(func=cmd_build, parser=build)


def _add_validate(sub):
    validate = sub.add_parser("validate", help="check FMUs (fmpy validate) and SSP systems before running them")
    validate.add_argument("paths", nargs="*", help=".fmu files or systems (default: the built FMUs and shipped systems)")
    validate.add_argument("--fmus", default=DEFAULT_FMUS, help=FMUS_HELP)
    validate.set_defaults(func=cmd_validate)


def _add_run(sub):
    run = sub.add_parser("run", help="co-simulate an SSP system (.ssp, or a folder with SystemStructure.ssd)")
    run.add_argument("system", help="system file or folder, or the name of a shipped system")
    run.add_argument("--set", action="append", default=[], metavar="COMPONENT.PARAMETER=VALUE",
                     help="override a parameter (repeatable)")
    run.add_argument("--algorithm", choices=("gauss-seidel", "jacobi"), default="gauss-seidel",
                     help="the master's step: inputs resolved in dependency order (gauss-seidel) or all from the "
                          "last step's outputs (jacobi)")
    run.add_argument("--stop-time", type=float, help="stop time in s (default: the SSD's DefaultExperiment)")
    run.add_argument("--step-size", type=float,
                     help="communication step in s (default: the step the SSD gives in its Open Simulation "
                          "Platform annotation)")
    run.add_argument("--output",
                     help="result CSV: a time column, then one column per output (the FMI cross-check format)")
    run.add_argument("--plot", help="PNG of trajectory, command and distance to the recovery point")
    run.add_argument("--R-f", dest="R_f", type=float, default=5.0, help="radius of the recovery area in m")
    run.add_argument("--json", action="store_true", help="print the metrics as one JSON object")
    run.add_argument("--fmus", default=DEFAULT_FMUS, help=FMUS_HELP)
    run.add_argument("--scenario", help="scenario file (YAML or JSON): time-stamped events, see docs/guide/scenarios.md")
    run.set_defaults(func=cmd_run)


def _add_hil(sub):
    hil = sub.add_parser("hil", help="run a system paced to the wall clock, components remote DCP slaves over UDP")
    hil.add_argument("system", help="system file or folder, or the name of a shipped system")
    hil.add_argument("--real-time-factor", type=float, default=1.0, help="K: 1 real time, K > 1 faster (default 1)")
    hil.add_argument("--remote", action="append", default=[], metavar="COMPONENT=dcp+udp://HOST:PORT",
                     help="this component is the DCP slave at that address (repeatable; IPv6 hosts in brackets)")
    hil.add_argument("--dcpx", action="append", default=[], metavar="COMPONENT=FILE",
                     help="the remote component's slave description (default: the one `seacosim serve` gives "
                          "its FMU)")
    hil.add_argument("--op-mode", choices=("nrt", "srt"), help="DCP operating mode of the slaves (default: srt "
                                                                "at real time, nrt at any other factor)")
    hil.add_argument("--hard-real-time", action="store_true",
                     help="DCP HRT: a step without its answer by the deadline ends the run (exit 3)")
    hil.add_argument("--step-size", type=float,
                     help="communication step in s (default: the step the SSD gives in its Open Simulation "
                          "Platform annotation)")
    hil.add_argument("--catch-up", choices=("burst", "skip"), default="burst",
                     help="after a late step: run the steps due back to back (burst), or move the schedule on by "
                          "the periods missed (skip)")
    hil.add_argument("--scenario", help="scenario file: component events and the links' network faults")
    hil.add_argument("--set", action="append", default=[], metavar="COMPONENT.PARAMETER=VALUE",
                     help="override a parameter of a local component (repeatable)")
    hil.add_argument("--stop-time", type=float, help="stop time in s (default: the SSD's DefaultExperiment)")
    hil.add_argument("--output",
                     help="result CSV: a time column, then one column per output (the FMI cross-check format)")
    hil.add_argument("--deadline", type=float, help="s of wall time a remote answer may take before the last "
                                                    "value is held (default: one step period, at least 5 ms)")
    hil.add_argument("--plot", help="PNG of the run, as `run --plot` draws it")
    hil.add_argument("--R-f", dest="R_f", type=float, default=5.0, help="radius of the recovery area in m")
    hil.add_argument("--max-lost", type=int, help="end the run (exit 2) once a link has lost more requests than this")
    hil.add_argument("--max-failsafe-steps", type=int,
                     help="end the run (exit 2) once a link has been in fail-safe for more steps than this")
    hil.add_argument("--json", action="store_true", help="print the report as one JSON object")
    hil.add_argument("--fmus", default=DEFAULT_FMUS, help=FMUS_HELP)
    _add_real_time_os(hil)
    hil.set_defaults(func=cmd_hil)


def _add_serve(sub):
    srv = sub.add_parser("serve", help="host an FMU as a DCP slave (the other side of hil --remote, or of any "
                                       "DCP master)")
    srv.add_argument("target", help="an .fmu, or SYSTEM.COMPONENT (its parameters and start time from the system)")
    srv.add_argument("--listen", default="dcp+udp://127.0.0.1:0",
                     help="dcp+udp://HOST:PORT (port 0: a free one, printed; IPv6 hosts in brackets)")
    srv.add_argument("--master", metavar="HOST", help="the only host whose STC_register starts a session (default: "
                                                      "any; DCP has no authentication)")
    srv.add_argument("--describe", metavar="FILE.dcpx",
                     help="write the slave description (.dcpx) for --listen's address and exit")
    srv.add_argument("--fmus", default=DEFAULT_FMUS, help=FMUS_HELP)
    _add_real_time_os(srv)
    srv.set_defaults(func=cmd_serve)


def cmd_info(args):
    from seacosim.orchestration.info import info, text

    described = info(args.target, args.fmus)
    print(json.dumps(described) if args.json else text(described))
    return 0


def _add_info(sub):
    inf = sub.add_parser("info", help="the ports, parameters (unit, range, default) and default experiment of an "
                                      "FMU or a system")
    inf.add_argument("target", help="an .fmu, a system file or folder, or the name of a shipped system")
    inf.add_argument("--json", action="store_true", help="print one JSON object")
    inf.add_argument("--fmus", default=DEFAULT_FMUS, help=FMUS_HELP)
    inf.set_defaults(func=cmd_info)


# each adds its subcommand, in the order `seacosim --help` lists them
COMMANDS = (_add_simulate, _add_demo, _add_lut, _add_tortuga_identify, _add_optimise, _add_sweep, _add_compare_mpc,
            _add_build, _add_validate, _add_info, _add_run, _add_hil, _add_serve)


def build_parser():
    parser = _Parser(prog="seacosim", description=__doc__)
    parser.add_argument("--version", action="version", version=f"seacosim {metadata.version('seacosim')}")
    sub = parser.add_subparsers(dest="command", required=True)
    for add in COMMANDS:
        add(sub)
    return parser


def _interrupted(args, interrupt):
    terminated = isinstance(interrupt, interrupts.Terminated)
    print(f"seacosim {args.command}: {'terminated (SIGTERM or SIGHUP)' if terminated else 'interrupted'}; "
          "the results written so far are kept", file=sys.stderr)
    return 143 if terminated else 130


def main(argv=None):
    try:
        args = build_parser().parse_args(argv)
    except KeyboardInterrupt:
        print("seacosim: interrupted", file=sys.stderr)
        return 130
    progress.quiet(getattr(args, "json", False))  # stdout is the result: no bars even on a terminal
    try:
        with interrupts.handled():
            return args.func(args)
    except (ValueError, RuntimeError, OSError) as error:  # RunError is a RuntimeError
        print(f"seacosim {args.command}: error: {error}", file=sys.stderr)
        return getattr(error, "exit_status", 2)  # a missed hard real-time deadline: 3
    except KeyboardInterrupt as interrupt:  # result files are closed on the way out, ending on whole rows
        return _interrupted(args, interrupt)
    except Exception as error:  # unforeseen: still one line; SEACOSIM_DEBUG=1 shows the traceback
        interrupt = interrupts.behind(error)
        if interrupt is not None:  # raised inside compiled code, which wraps it (numba: SystemError)
            return _interrupted(args, interrupt)
        if os.environ.get("SEACOSIM_DEBUG"):
            raise
        print(f"seacosim {args.command}: error: {type(error).__name__}: {error} "
              "(SEACOSIM_DEBUG=1 shows where)", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
