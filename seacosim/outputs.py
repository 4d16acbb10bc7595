"""Output paths checked before any work: a result goes to a regular file in a writable folder,
under the name the user gave (no suffix added behind their back)."""

import os
from pathlib import Path


def output_path(path, option, suffixes=None):
    """`path` as a Path, its folder made; ValueError naming the option for a path that exists
    and is not a regular file (a folder, a device, a pipe: a pipe would block the run, a device
    be replaced), a folder that cannot be made or written, or a name without one of `suffixes`."""
    if path is None:
        return None
    path = Path(path)
    if suffixes and path.suffix.lower() not in suffixes:
        raise ValueError(f"{option} {path}: the name must end in {' or '.join(suffixes)}")
    if path.exists() and not path.is_file():
        raise ValueError(f"{option} {path}: not a regular file (a folder, a device or a pipe)")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ValueError(f"{option} {path}: its folder cannot be made ({error.strerror}: {error.filename})") from None
    if not os.access(path.parent, os.W_OK):
        raise ValueError(f"{option} {path}: its folder {path.parent} is not writable")
    return path


PLOT_SUFFIXES = (".png", ".pdf", ".svg")
