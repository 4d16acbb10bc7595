"""Files a command reads on a user's word (scenarios, checkpoints, coefficient tables): regular
files of a bounded size only, so that /dev/zero, a FIFO or a folder given by mistake is refused
with the reason at once instead of filling memory or waiting for ever."""

import os
import stat

MiB = 1 << 20


def read_bounded(path, limit, what, error=ValueError):
    """The bytes of the regular file `path`, at most `limit` of them; `error` naming `what` and
    the path for anything else (a FIFO is opened without blocking, and nothing is read from it)."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
    except OSError as failure:
        raise error(f"{what} {path}: {failure.strerror}") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise error(f"{what} {path}: not a regular file (a {_kind(info.st_mode)}); give a file")
        if info.st_size > limit:
            raise error(f"{what} {path}: {info.st_size} bytes, more than the {_size(limit)} a {what} may have")
        chunks, size = [], 0
        while size <= limit:  # a file that grows while it is read stops at the limit too
            chunk = os.read(fd, min(limit + 1 - size, MiB))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
        if size > limit:
            raise error(f"{what} {path}: grew past the {_size(limit)} a {what} may have while it was read")
        return b"".join(chunks)
    except OSError as failure:
        raise error(f"{what} {path}: {failure.strerror}") from None
    finally:
        os.close(fd)


def _kind(mode):
    for test, name in ((stat.S_ISDIR, "folder"), (stat.S_ISFIFO, "FIFO"), (stat.S_ISCHR, "character device"),
                       (stat.S_ISBLK, "block device"), (stat.S_ISSOCK, "socket")):
        if test(mode):
            return name
    return "special file"


def _size(n):
    return f"{n // MiB} MiB" if n % MiB == 0 else f"{n} bytes"
