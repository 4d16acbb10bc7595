"""Run a system in libcosim (libcosimpy) and save the plant's trajectory: python THIS SYSTEM OUT.npy N.

A separate process: libcosim frees its pythonfmu FMUs while the interpreter shuts down, which
must not take a pytest run with it.
"""

import sys

import numpy as np
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver

NAMES = ["x", "y", "psi", "u", "v", "r"]


def main(system, output, n):
    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_ssp_file(system)
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    slaves = {info.name.decode(): info.index for info in execution.slave_infos()}
    refs = {v.name.decode(): v.reference for v in execution.slave_variables(slaves["Plant"])}
    trajectory = []
    for _ in range(n):
        execution.step(1)
        trajectory.append(observer.last_real_values(slaves["Plant"], [refs[name] for name in NAMES]))
    np.save(output, np.array(trajectory))
    sys.stdout.flush()


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], int(sys.argv[3]))
