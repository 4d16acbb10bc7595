"""A process that sees no Python installation of this machine, as a machine without Python would
be: in a mount namespace of its own (util-linux unshare, as root), a tmpfs over every Python's
folders (this interpreter's prefix and base prefix, the virtual environment, pyenv,
/usr/lib/python3*, /usr/local/lib/python3*), /dev/null over every libpython the dynamic linker
knows and every python executable, no ~/.cache or ~/.local, and an environment of PATH alone.
Only the system libraries stay."""

import glob
import shutil
import subprocess
import sys
from functools import lru_cache
from pathlib import Path


def _hidden():
    home = Path.home()
    folders = {sys.prefix, sys.base_prefix, str(home / ".pyenv"), str(home / ".cache"), str(home / ".local"),
               *glob.glob("/usr/lib/python3*"), *glob.glob("/usr/local/lib/python3*")}
    listed = subprocess.run(["ldconfig", "-p"], capture_output=True, text=True).stdout
    files = {line.rpartition("=> ")[2].strip() for line in listed.splitlines() if "libpython" in line}
    files |= {*glob.glob("/usr/lib/x86_64-linux-gnu/libpython*"), *glob.glob("/usr/bin/python*"),
              *glob.glob("/usr/local/bin/python*")}
    folders = sorted(f for f in folders if Path(f).is_dir())
    outermost = [f for f in folders if not any(Path(f).is_relative_to(g) and f != g for g in folders)]
    # a link leads to its target, which gets /dev/null
    files = {str(Path(f).resolve()) for f in files if Path(f).exists()}
    return outermost, sorted(f for f in files if not any(Path(f).is_relative_to(g) for g in outermost))


@lru_cache(maxsize=1)
def unavailable():
    """Why no sandbox can be made here (None: it can)."""
    if shutil.which("unshare") is None:
        return "no unshare (util-linux)"
    probe = subprocess.run(["unshare", "-m", "--propagation", "private", "true"], capture_output=True, text=True)
    return None if probe.returncode == 0 else f"unshare -m is not permitted here: {probe.stderr.strip()}"


def run(argv, read_only=(), timeout=600, cpuinfo=None):
    """subprocess.run of `argv` in the sandbox (text output captured); the folders `read_only`
    are remounted read-only there; `cpuinfo`: a file that stands for /proc/cpuinfo there (a CPU
    with other flags)."""
    folders, files = _hidden()
    script = "set -e\n" + "".join(f'mount -t tmpfs none "{f}"\n' for f in folders) \
        + "".join(f'mount --bind /dev/null "{f}"\n' for f in files) \
        + "".join(f'mount --bind "{f}" "{f}"\nmount -o remount,bind,ro "{f}"\n' for f in read_only) \
        + (f'mount --bind "{cpuinfo}" /proc/cpuinfo\n' if cpuinfo else "") \
        + 'exec env -i PATH=/usr/bin:/bin HOME=/nonexistent "$@"\n'
    return subprocess.run(["unshare", "-m", "--propagation", "private", "sh", "-c", script, "sandbox",
                           *map(str, argv)], capture_output=True, text=True, timeout=timeout)
