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


def _identity(path):
    """(device, inode) of the file at `path` (links followed), or None where there is none."""
    try:
        info = os.stat(path)
    except OSError:
        return None
    return info.st_dev, info.st_ino


def refuse_onto(outputs, read, error=ValueError):
    """`error` naming the option of an output (`outputs`: option -> path, None for none) that
    is a file the command reads (`read`: paths): the same path, a symbolic or a hard link to it;
    or that another option writes too."""
    read_files = {_identity(path) for path in read} - {None}
    taken = {}
    for option, path in outputs.items():
        if path is None:
            continue
        identity = _identity(path)
        if identity in read_files:
            raise error(f"{option} {path}: the command reads that file; it would be overwritten")
        key = identity or Path(path).resolve()
        if key in taken:
            raise error(f"{option} {path}: {taken[key]} writes that file too")
        taken[key] = option
