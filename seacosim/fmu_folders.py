"""Where the FMUs of each FMI version lie, for the build that writes them and the systems that
name them: the FMI 3.0 builds go beside the FMI 2.0 ones, into the folder named as theirs with a
3 (build/fmus3 for build/fmus), and a system names an FMI 3.0 component's source
resources/fmi3/<Name>.fmu (an FMI 2.0 one resources/<Name>.fmu)."""

from pathlib import Path

FMI3_SOURCES = "fmi3"  # the folder of FMI 3.0 sources under a system's resources/


def fmi3_folder(fmu_dir):
    """Where the FMI 3.0 builds lie beside the FMI 2.0 builds in `fmu_dir`."""
    fmu_dir = Path(fmu_dir)
    return fmu_dir.with_name(fmu_dir.name + "3")


def output_folder(fmu_dir, fmi):
    """The folder of the FMI `fmi` builds for the FMI 2.0 folder `fmu_dir`."""
    return Path(fmu_dir) if fmi == 2 else fmi3_folder(fmu_dir)


def fmi_version(source):
    """The FMI version of a system's component source: 3 for resources/fmi3/<Name>.fmu, else 2."""
    return 3 if Path(source).parent.name == FMI3_SOURCES else 2


def built_fmu(source, fmu_dir):
    """The build of a system's component source in the FMU folder `fmu_dir` (or its FMI 3.0 folder)."""
    return output_folder(fmu_dir, fmi_version(source)) / Path(source).name


def archive_member(source):
    """Where a packed .ssp holds the FMU of a component source."""
    prefix = f"{FMI3_SOURCES}/" if fmi_version(source) == 3 else ""
    return f"resources/{prefix}{Path(source).name}"
