"""Build the FMUs into build/fmus/ (FMI 2.0) and build/fmus3/ (FMI 3.0), and the systems into
build/systems/: `seacosim build` as a script (the logic lives in seacosim/fmu_build.py; seacosim
must be installed, e.g. `make fmus`)."""

from seacosim.fmu_build import main

if __name__ == "__main__":
    main()
