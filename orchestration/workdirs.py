"""Private extraction folders of a run (an .ssp's members, each FMU instance's files).

Each folder is named seacosim_<kind>_<pid>_<random> in the temporary directory, so that a run
killed before its cleanup (kill -9, power loss) leaves folders the next run can recognise and
remove: those whose process no longer exists. Archives are extracted with bounds on the number
of members and their size, and no member may land outside its folder.
"""

import os
import re
import shutil
import tempfile
import zipfile
import zlib
from pathlib import Path, PurePosixPath

MAX_ARCHIVE_BYTES = 4 << 30  # extracted size of one archive, all members together
MAX_ARCHIVE_MEMBERS = 10000
_NAME = re.compile(r"^seacosim_[a-z]+_(\d+)_")


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


def remove_stale():
    """Remove the extraction folders of runs whose process is gone; returns how many."""
    removed = 0
    for entry in Path(tempfile.gettempdir()).glob("seacosim_*_*_*"):
        match = _NAME.match(entry.name)
        if match and entry.is_dir() and int(match.group(1)) != os.getpid() and not _alive(int(match.group(1))):
            shutil.rmtree(entry, ignore_errors=True)
            removed += 1
    return removed


# what zipfile raises for a damaged archive: a bad CRC or header, a broken deflate stream, a
# member cut short, an unknown compression method, an encrypted member
UNREADABLE = (zipfile.BadZipFile, OSError, zlib.error, EOFError, NotImplementedError, RuntimeError, ValueError)


def private_dir(kind):
    return tempfile.mkdtemp(prefix=f"seacosim_{kind}_{os.getpid()}_")


def check_archive(archive, error, what="zip archive"):
    """Refuse (`error(message)`) an archive that is not a zip, holds too many or too large
    members, or a member that would land outside its folder; without extracting it."""
    try:
        with zipfile.ZipFile(archive) as opened:
            members = opened.infolist()
    except UNREADABLE as failure:
        raise error(f"{archive}: not an {what} ({failure})") from None
    if len(members) > MAX_ARCHIVE_MEMBERS:
        raise error(f"{archive}: {len(members)} members, more than {MAX_ARCHIVE_MEMBERS}")
    total = 0
    for member in members:
        name = PurePosixPath(member.filename)
        if name.is_absolute() or ".." in name.parts or "\\" in member.filename or ":" in member.filename:
            raise error(f"{archive}: member {member.filename!r} would be extracted outside the archive's folder")
        total += member.file_size
        if total > MAX_ARCHIVE_BYTES:
            raise error(f"{archive}: more than {MAX_ARCHIVE_BYTES >> 30} GiB once extracted")


def extract(archive, kind, error, what="zip archive"):
    """Extract a zip archive (`check_archive`) into a new private folder."""
    check_archive(archive, error, what)
    folder = private_dir(kind)
    try:
        with zipfile.ZipFile(archive) as opened:
            opened.extractall(folder)
    except UNREADABLE as failure:
        shutil.rmtree(folder, ignore_errors=True)
        raise error(f"{archive}: cannot be extracted ({failure})") from None
    return folder
