"""Each FMU on its own in fmpy's command line, `fmpy simulate`, with CSV inputs.

1. MedusaPlant.fmu driven by a CSV of thruster commands: both stern thrusters at 40 % until
   the starboard one fails at fault_time = 50 s, then the vehicle turns on the portside one.
2. FourierHoming.fmu and SwitchingHoming.fmu driven by the recorded plant outputs (x, y, psi)
   of a homing run, as a hardware-in-the-loop bench would replay a logged trajectory.

Run `seacosim build` (or `make fmus`) first; results go to the folder given (default results/standalone/).
"""

import csv
import subprocess
import sys
from pathlib import Path

FMUS = Path("build") / "fmus"  # `seacosim build` writes them there, in the working directory
FMPY = [sys.executable, "-m", "fmpy"]  # the `fmpy` command of this environment


def write_csv(path, columns, rows):
    with open(path, "w", newline="") as f:
        writer = csv.writer(f, quoting=csv.QUOTE_NONNUMERIC)
        writer.writerow(columns)
        writer.writerows(rows)


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], [[float(v) for v in row] for row in rows[1:]]


def fmpy_simulate(fmu, output, stop_time, input_file=None, start_values=()):
    """`fmpy simulate` with communication step = output interval = 0.1 s."""
    command = [*FMPY, "simulate", str(fmu), "--stop-time", str(stop_time), "--output-interval", "0.1",
               "--output-file", str(output)]
    if input_file:
        command += ["--input-file", str(input_file)]
    if start_values:
        command += ["--start-values", *map(str, start_values)]
    subprocess.run(command, check=True)
    return read_csv(output)


def plant_with_commands(folder, stop_time=100.0):
    commands = folder / "plant_commands.csv"
    write_csv(commands, ["time", "a_port", "a_starboard", "current_x", "current_y"],
              [[0.0, 40.0, 40.0, 0.0, 0.0], [stop_time, 40.0, 40.0, 0.0, 0.0]])
    return fmpy_simulate(FMUS / "MedusaPlant.fmu", folder / "plant_result.csv", stop_time, commands,
                         ["failed_thruster", 1, "fault_time", 50.0, "x0", 0.0, "y0", 0.0, "psi0", 0.0])


def controller_on_recorded_plant(folder, fmu_name, recorded):
    """Replay recorded (time, x, y, psi) rows into a controller FMU."""
    inputs = folder / "recorded_plant_outputs.csv"
    write_csv(inputs, ["time", "x", "y", "psi"], recorded)
    return fmpy_simulate(FMUS / f"{fmu_name}.fmu", folder / f"{fmu_name}_result.csv", recorded[-1][0], inputs)


def main(folder=Path("results") / "standalone"):
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    columns, rows = plant_with_commands(folder)
    print(f"MedusaPlant: {len(rows)} rows, final {dict(zip(columns, rows[-1]))}")
    pick = [columns.index(name) for name in ("time", "x", "y", "psi")]
    recorded = [[row[k] for k in pick] for row in rows]
    for name in ("FourierHoming", "SwitchingHoming"):
        c, r = controller_on_recorded_plant(folder, name, recorded)
        print(f"{name}: a_port from {min(row[c.index('a_port')] for row in r):.2f} "
              f"to {max(row[c.index('a_port')] for row in r):.2f} % over {len(r)} rows")


if __name__ == "__main__":
    main(*sys.argv[1:])
