"""Microseconds per macro step of the 3-FMU MEDUSA homing system (MedusaPlant, FourierHoming,
ThrusterPower): the project's master (Gauss-Seidel and Jacobi; Gauss-Seidel on the FMI 3.0
builds too), fmpy's simulate_ssp on the same FMUs, and the raw cost of the FMI calls a
Gauss-Seidel step makes, measured side by side in one run. Per-step figures are the difference
between a 3000-step and a 1000-step run, so that instantiation and initialisation drop out.
Needs `make fmus`."""

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from machine import describe  # noqa: E402

from fmpy.ssp.simulation import simulate_ssp  # noqa: E402

from seacosim.orchestration.algorithms import GAUSS_SEIDEL, JACOBI  # noqa: E402
from seacosim.orchestration.instance import Instance  # noqa: E402
from seacosim.orchestration.master import run  # noqa: E402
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


def master(algorithm, fmus=FMUS, name="medusa_fourier"):
    system = load_system(SYSTEMS[name], fmus)
    return lambda n: run(system, algorithm=algorithm, stop_time=n * H)


def fmpy_ssp(n):
    simulate_ssp(str(SSP), stop_time=n * H, step_size=H)


class RawLoop:
    """The FMI calls of Gauss-Seidel steps, with value references worked out beforehand, on one
    set of instances that `steps(n)` advances n steps further each call."""

    def __init__(self, fmus=FMUS):
        system = load_system(SYSTEMS["medusa_fourier"], fmus)
        self.instances = [Instance(system.components[name]) for name in ("Plant", "Controller", "Power")]
        for inst in self.instances:
            inst.fmu.setupExperiment(startTime=0.0)
            inst.fmu.enterInitializationMode()
            inst.fmu.exitInitializationMode()
        plant, law, power = self.instances
        vr = lambda inst, names: [inst.variables[name].valueReference for name in names]  # noqa: E731
        self.vrs = (vr(plant, ["x", "y", "psi", "u", "v", "r"]), vr(law, ["x", "y", "psi"]),
                    vr(law, ["a_port", "a_starboard"]), vr(plant, ["a_port", "a_starboard"]), vr(power, ["a", "u", "r"]),
                    vr(power, ["P", "E", "I", "n"]))
        self.i = 0

    def steps(self, n):
        plant, law, power = (inst.fmu for inst in self.instances)
        plant_out, law_in, law_out, plant_in, power_in, power_out = self.vrs
        for i in range(self.i, self.i + n):
            t = i * H
            x, y, psi, u, v, r = plant.getReal(plant_out)
            law.setReal(law_in, [x, y, psi])
            a_port, a_starboard = law.getReal(law_out)
            plant.setReal(plant_in, [a_port, a_starboard])
            power.setReal(power_in, [a_port, u, r])
            power.getReal(power_out)
            for fmu in (plant, law, power):
                fmu.doStep(t, H)
        self.i += n

    def close(self):
        for inst in self.instances:
            inst.free()


def raw_fmi(n, fmus=FMUS):
    """n Gauss-Seidel steps of raw FMI calls on fresh instances."""
    loop = RawLoop(fmus)
    try:
        loop.steps(n)
    finally:
        loop.close()


def main():
    if not SSP.is_file():
        sys.exit(f"{SSP} is missing: run `make fmus` first")
    results = {
        "project master, Gauss-Seidel": per_step(master(GAUSS_SEIDEL)),
        "project master, Jacobi": per_step(master(JACOBI)),
        "project master, Gauss-Seidel, FMI 3.0": per_step(master(GAUSS_SEIDEL, name="medusa_fourier_fmi3")),
        "fmpy simulate_ssp (Jacobi)": per_step(fmpy_ssp),
        "raw FMI calls of a Gauss-Seidel step": per_step(raw_fmi),
    }
    raw = results["raw FMI calls of a Gauss-Seidel step"]
    print(f"machine: {describe()}")
    print("MEDUSA homing system, 3 FMUs, microseconds per macro step:")
    for name, us in results.items():
        print(f"  {name:40s} {us:8.1f} us  ({us / raw:.2f}x the raw FMI calls)")
    print(f"  master overhead ratio (Gauss-Seidel / raw): {results['project master, Gauss-Seidel'] / raw:.2f}")
    print(f"  FMI 3.0 / FMI 2.0 builds under Gauss-Seidel: "
          f"{results['project master, Gauss-Seidel, FMI 3.0'] / results['project master, Gauss-Seidel']:.2f}")


if __name__ == "__main__":
    main()
