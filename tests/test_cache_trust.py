"""The compiled-code cache is trusted as ssh trusts ~/.ssh: made 0700, refused (with a line
saying why, the run going on in a private folder) when it or an entry belongs to another user or
is writable by others; a damaged numba entry is a miss, compiled afresh, not an error."""

import os
import stat
import subprocess
import sys

import pytest

from seacosim import cache_trust


def test_a_new_cache_folder_is_private(tmp_path):
    folder = tmp_path / "cache" / "numba"
    assert cache_trust.trusted_folder(folder) == folder
    assert stat.S_IMODE(folder.stat().st_mode) == 0o700


@pytest.mark.parametrize("where, mode, why", [("folder", 0o777, "is writable by its group and others"),
                                               ("entry", 0o646, "is writable by others"),
                                               ("entry", 0o664, "is writable by its group")])
def test_a_folder_others_can_write_to_is_not_used(tmp_path, capsys, where, mode, why):
    folder = tmp_path / "shared"
    folder.mkdir(mode=0o700)
    planted = folder / "seacosim_kernel_batch_0123456789abcdef.py"
    planted.write_text("raise SystemExit('planted code ran')\n")
    (folder if where == "folder" else planted).chmod(mode)
    used = cache_trust.trusted_folder(folder)
    assert used != folder and stat.S_IMODE(used.stat().st_mode) == 0o700 and not any(used.iterdir())
    line = capsys.readouterr().err.strip()
    assert line.startswith("seacosim: not using the compiled-code cache:") and why in line
    assert str(folder if where == "folder" else planted) in line


@pytest.mark.skipif(os.getuid() != 0, reason="giving a file to another user needs root")
def test_an_entry_of_another_user_is_not_trusted(tmp_path, capsys):
    folder = tmp_path / "cache"
    folder.mkdir(mode=0o700)
    entry = folder / "index.nbi"
    entry.write_bytes(b"")
    os.chown(entry, 12345, -1)
    assert cache_trust.trusted_folder(folder) != folder
    assert "belongs to user 12345" in capsys.readouterr().err


def test_a_folder_above_the_cache_that_others_can_write_to_is_not_trusted(tmp_path):
    """Another user could rename the checked folder away and put theirs in its place after the
    check (an attack pass did, 4 times in 5): the folders above must be safe too; a sticky one
    such as /tmp is (others cannot rename what is not theirs)."""
    parent = tmp_path / "shared"
    parent.mkdir()
    parent.chmod(0o777)
    assert "shared (a folder above it) is writable by others than its owner" in \
        cache_trust.why_untrusted(parent / "seacosim" / "numba")
    parent.chmod(0o1777)
    assert cache_trust.why_untrusted(parent / "seacosim" / "numba") is None


def test_a_symbolic_link_in_the_cache_is_not_trusted(tmp_path):
    folder = tmp_path / "cache"
    folder.mkdir(mode=0o700)
    (folder / "link.nbi").symlink_to("/etc/passwd")
    assert "is a symbolic link" in cache_trust.why_untrusted(folder)


KERNEL = """
from numba import njit

@njit(cache=True)
def plus_one(x):
    return x + 1
"""


def test_numba_uses_only_a_trusted_cache_and_reads_a_damaged_entry_as_a_miss(tmp_path):
    (tmp_path / "kernel.py").write_text(KERNEL)
    cache = tmp_path / "cache"
    run = [sys.executable, "-c", "import os; from seacosim.jit import numba_enabled; numba_enabled(); "
                                 "import kernel; print(kernel.plus_one(41), os.environ['NUMBA_CACHE_DIR'])"]
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), "PYTHONPATH": str(tmp_path)}
    first = subprocess.run(run, env=env, capture_output=True, text=True, check=True)
    assert first.stdout.split() == ["42", str(cache)]
    (index,) = cache.rglob("*.nbi")
    index.write_bytes(b"\x80\x04garbage, not a pickle")  # a crash mid-write
    again = subprocess.run(run, env=env, capture_output=True, text=True)
    assert again.returncode == 0 and again.stdout.split()[0] == "42", again.stderr
    assert "dropped a damaged compiled-code cache entry" in again.stderr
    assert subprocess.run(run, env=env, capture_output=True, text=True).stderr == ""  # rewritten whole
    index.unlink()
    index.mkdir(mode=0o700)  # a folder where the index file was
    folder = subprocess.run(run, env=env, capture_output=True, text=True)
    assert folder.returncode == 0 and folder.stdout.split()[0] == "42", folder.stderr
    assert "dropped a damaged compiled-code cache entry" in folder.stderr and index.is_file()
    index.unlink()
    os.mkfifo(index)  # would block numba's read for ever
    fifo = subprocess.run(run, env=env, capture_output=True, text=True, timeout=120)
    assert fifo.returncode == 0 and fifo.stdout.split()[1] != str(cache), fifo.stderr
    assert f"{index} is neither a file nor a folder" in fifo.stderr
    index.unlink()
    cache.chmod(0o777)
    shared = subprocess.run(run, env=env, capture_output=True, text=True, check=True)
    assert shared.stdout.split()[1] != str(cache) and "is writable by its group and others" in shared.stderr
