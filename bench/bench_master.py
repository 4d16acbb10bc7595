"""Microseconds per macro step of the 3-FMU MEDUSA homing system (MedusaPlant, FourierHoming,
ThrusterPower): the project's master (Gauss-Seidel and Jacobi), fmpy's simulate_ssp on the same
FMUs, and the raw cost of the FMI calls a Gauss-Seidel step makes, measured side by side in one
run. Per-step figures are the difference between a 3000-step and a 1000-step run, so that
instantiation and initialisation drop out. Needs `make fmus`."""

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from machine import describe  # noqa: E402

from fmpy.ssp.simulation import simulate_ssp  # noqa: E402

from seacosim.orchestration.master import GAUSS_SEIDEL, JACOBI, Instance, run  # noqa: E402
from seacosim.orchestration.shipped import SYSTEMS  # noqa: E402
from seacosim.orchestration.system import load_system  # noqa: E402

FMUS = Path("build") / "fmus"  # `make fmus` writes them, with the packed systems beside
SSP = Path("build") / "systems" / "medusa_fourier.ssp"
H = 0.1


def per_step(fn, short=1000, long=3000, repeats=3):
    """Microseconds per step: best of `repeats` of fn(long) - fn(short), over long - short steps."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn(short)
        t1 = time.perf_counter()
        fn(long)
        t2 = time.perf_counter()
        best = min(best, ((t2 - t1) - (t1 - t0)) / (long - short))
    return best * 1e6


def master(algorithm):
    system = load_system(SYSTEMS["medusa_fourier"], FMUS)
    return lambda n: run(system, algorithm, stop_time=n * H)


def fmpy_ssp(n):
    simulate_ssp(str(SSP), stop_time=n * H, step_size=H)


def raw_fmi(n):
    """The FMI calls of one Gauss-Seidel step, with value references worked out beforehand."""
    system = load_system(SYSTEMS["medusa_fourier"], FMUS)
    plant, law, power = (Instance(system.components[name]) for name in ("Plant", "Controller", "Power"))
    for inst in (plant, law, power):
        inst.fmu.setupExperiment(startTime=0.0)
        inst.fmu.enterInitializationMode()
        inst.fmu.exitInitializationMode()
    vr = lambda inst, names: [inst.variables[name].valueReference for name in names]  # noqa: E731
    plant_out, law_in, law_out = vr(plant, ["x", "y", "psi", "u", "v", "r"]), vr(law, ["x", "y", "psi"]), vr(law, ["a_port", "a_starboard"])
    plant_in, power_in, power_out = vr(plant, ["a_port", "a_starboard"]), vr(power, ["a", "u", "r"]), vr(power, ["P", "E", "I", "n"])
    try:
        for i in range(n):
            t = i * H
            x, y, psi, u, v, r = plant.fmu.getReal(plant_out)
            law.fmu.setReal(law_in, [x, y, psi])
            a_port, a_starboard = law.fmu.getReal(law_out)
            plant.fmu.setReal(plant_in, [a_port, a_starboard])
            power.fmu.setReal(power_in, [a_port, u, r])
            power.fmu.getReal(power_out)
            for inst in (plant, law, power):
                inst.fmu.doStep(t, H)
    finally:
        for inst in (plant, law, power):
            inst.free()


def main():
    if not SSP.is_file():
        sys.exit(f"{SSP} is missing: run `make fmus` first")
    results = {
        "project master, Gauss-Seidel": per_step(master(GAUSS_SEIDEL)),
        "project master, Jacobi": per_step(master(JACOBI)),
        "fmpy simulate_ssp (Jacobi)": per_step(fmpy_ssp),
        "raw FMI calls of a Gauss-Seidel step": per_step(raw_fmi),
    }
    raw = results["raw FMI calls of a Gauss-Seidel step"]
    print(f"machine: {describe()}")
    print("MEDUSA homing system, 3 pythonfmu FMUs, microseconds per macro step:")
    for name, us in results.items():
        print(f"  {name:40s} {us:8.1f} us  ({us / raw:.2f}x the raw FMI calls)")
    print(f"  master overhead ratio (Gauss-Seidel / raw): {results['project master, Gauss-Seidel'] / raw:.2f}")


if __name__ == "__main__":
    main()
