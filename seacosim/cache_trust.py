"""Whether a folder of compiled code may be trusted, the way ssh trusts ~/.ssh.

numba's on-disk cache is pickle, and the batch engine imports kernel modules generated into
the same folder: whoever can write there runs code in every later process. So the folder is
made 0700, and it and every entry in it must belong to this user and be writable by nobody
else; otherwise the run goes on without it, in a private folder of its own (one line says
why). A damaged entry of numba's (a crash mid-write, a full disk) is read as a miss and
removed, so that its kernel compiles afresh instead of failing the run.
"""

import atexit
import os
import shutil
import stat
import sys
import tempfile
from pathlib import Path


def untrusted(path):
    """Why `path` may not be trusted, or None."""
    info = os.lstat(path)
    if stat.S_ISLNK(info.st_mode):
        return "is a symbolic link"
    if not (stat.S_ISREG(info.st_mode) or stat.S_ISDIR(info.st_mode)):  # a FIFO would block numba's read
        return "is neither a file nor a folder"
    if info.st_uid != os.getuid():
        return f"belongs to user {info.st_uid}, not to this user ({os.getuid()})"
    writers = [who for who, bit in (("its group", stat.S_IWGRP), ("others", stat.S_IWOTH)) if info.st_mode & bit]
    return f"is writable by {' and '.join(writers)}" if writers else None


def untrusted_ancestor(path):
    """Why a folder above `path` may not be trusted, or None: as ssh asks of the folders above
    ~/.ssh, each must belong to this user or root and be writable by nobody else, unless its
    sticky bit keeps others from renaming what is not theirs (/tmp). Otherwise another user could
    swap the checked folder for one of their own after the check."""
    for parent in Path(path).absolute().parents:
        info = os.stat(parent)
        if info.st_uid not in (0, os.getuid()):
            return f"{parent} (a folder above it) belongs to user {info.st_uid}"
        if info.st_mode & (stat.S_IWGRP | stat.S_IWOTH) and not info.st_mode & stat.S_ISVTX:
            return f"{parent} (a folder above it) is writable by others than its owner"
    return None


def why_untrusted(folder):
    """None if `folder` (made 0700 when missing), the folders above it and all in it may be
    trusted, else the reason, naming the entry."""
    folder.mkdir(mode=0o700, parents=True, exist_ok=True)
    why = untrusted_ancestor(folder)
    if why is not None:
        return why
    for path in (folder, *folder.rglob("*")):
        why = untrusted(path)
        if why is not None:
            return f"{path} {why}"
    return None


def tolerate_damaged_entries():
    """Make numba read a cache entry that does not load (truncated, garbage: a crash mid-write, a
    full disk) as a miss: the entry is removed, said once, and its kernel compiles afresh."""
    from numba.core import caching

    cache_file = caching.IndexDataCacheFile
    if getattr(cache_file, "_seacosim_tolerant", False):
        return
    load_index, load = cache_file._load_index, cache_file.load

    def dropped(path):
        if Path(path).is_dir():  # a folder where numba keeps a file
            shutil.rmtree(path, ignore_errors=True)
        else:
            Path(path).unlink(missing_ok=True)
        print(f"seacosim: dropped a damaged compiled-code cache entry, compiling afresh: {path}", file=sys.stderr)

    def tolerant_index(self):
        try:
            return load_index(self)
        except Exception:  # unpickling garbage raises anything
            dropped(self._index_path)
            return {}

    def tolerant_load(self, key):
        try:
            return load(self, key)
        except Exception:
            dropped(self._index_path)
            return None

    cache_file._load_index, cache_file.load, cache_file._seacosim_tolerant = tolerant_index, tolerant_load, True


def trusted_folder(folder):
    """`folder` if it may be trusted, else a private temporary
    folder, removed at exit, with one line on stderr saying why."""
    folder = Path(folder)
    try:
        why = why_untrusted(folder)
    except OSError as error:
        why = f"{folder} cannot be used ({error.strerror})"
    if why is None:
        return folder
    private = Path(tempfile.mkdtemp(prefix="seacosim-numba-"))
    atexit.register(shutil.rmtree, private, ignore_errors=True)
    print(f"seacosim: not using the compiled-code cache: {why}; compiling into {private} for this run",
          file=sys.stderr)
    return private
