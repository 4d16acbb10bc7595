import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest

from seacosim.controllers.fourier_homing.coefficients import load_table
from seacosim.orchestration.homing.runs import CHI0_WORST


def pytest_configure(config):
    # one folder of compiled kernels for every build of the run, in this process and the ones it
    # starts (a fresh venv's, a sandbox's): MpcHoming's prediction is compiled once, not per build
    if "SEACOSIM_COMPILED_CACHE" not in os.environ:
        config._seacosim_compiled = tempfile.mkdtemp(prefix="seacosim_compiled_")
        os.environ["SEACOSIM_COMPILED_CACHE"] = config._seacosim_compiled


def pytest_unconfigure(config):
    folder = getattr(config, "_seacosim_compiled", None)
    if folder:
        shutil.rmtree(folder, ignore_errors=True)


@pytest.fixture(scope="session")
def table_b8():
    return load_table()


@pytest.fixture(scope="session")
def chi0w():
    return np.array(CHI0_WORST)


@pytest.fixture(scope="session")
def fmus(tmp_path_factory):
    """All FMI 2.0 FMUs, built from this checkout into a temporary folder: {name: path}."""
    from seacosim.components import COMPONENTS
    from seacosim.fmu_build import build_fmu

    folder = tmp_path_factory.mktemp("fmus")
    return {name: build_fmu(name, output=folder) for name in COMPONENTS}


@pytest.fixture(scope="session")
def fmus3(fmus):
    """All FMI 3.0 FMUs, built beside the FMI 2.0 ones (fmu_folders.fmi3_folder): {name: path}."""
    from seacosim.fmu_build import build_fmu

    folder = Path(fmus["MedusaPlant"]).parent
    return {name: build_fmu(name, output=folder, fmi=3) for name in fmus}


@pytest.fixture(scope="session")
def fmu_dir(fmus, fmus3):
    """The folder of the built FMUs, where the shipped systems' FMUs are looked for (FMI 3.0
    ones in its FMI 3.0 folder)."""
    return Path(fmus["MedusaPlant"]).parent
