"""Build the FMUs into build/fmus/ (the logic lives in seacosim/fmu_build.py)."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from seacosim.fmu_build import main  # noqa: E402

if __name__ == "__main__":
    main()
