"""Files written whole or not at all: reserved temporary names, durable writes, and the
writers of this host (a temporary name and a claim carry the writer's host and pid).

Every atomic write of the package -- run files (store), catalogs and manifests
(campaign), report pages and assets, figures, VTK -- reserves its temporary name with
:func:`temp_path_for`, writes it, flushes it and renames it into place.  These names are
re-exported by :mod:`organoid_cli.store`, where earlier code imported them from.
"""
from __future__ import annotations

import os
import secrets
from pathlib import Path
from typing import Any


def first_line(err: BaseException) -> str:
    """The first line of an exception's message, or its type's name when it has none."""
    return str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__


def fsync_path(path: Path) -> None:
    """Best-effort durability: flush a file (or a directory entry) to the disk."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


#: Temporary names: ``.<name>.tmp-<host>-<pid>-<random>`` (host and pid tell a
#: left-over of a killed writer from a file another process is still writing).
TEMP_MARK = ".tmp-"


def this_host() -> str:
    """This machine's name as written into temporary and claim file names (no '-')."""
    import socket

    return socket.gethostname().replace("-", "_") or "host"


def local_writer_dead(host: str, pid: Any) -> bool:
    """True when a writer recorded as (host, pid) is a process of this host that no longer
    exists; False for a live process, a process of another host (it cannot be checked
    from here) or an unreadable pid."""
    if host != this_host() or not str(pid).isdigit() or int(pid) <= 0:
        return False
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return True
    except PermissionError:  # alive, owned by someone else
        pass
    return False


def write_error(err: OSError) -> str:
    """The reason of a failed write in a few words: "disk full" for a full file system or
    a file-size limit (ENOSPC, EDQUOT, EFBIG -- also when HDF5 reports it in its own
    words), else the system's message."""
    import errno

    words = ("No space left", "File too large", "Disk quota", "write failed")
    if getattr(err, "errno", None) in (errno.ENOSPC, errno.EDQUOT, errno.EFBIG) or any(w in str(err) for w in words):
        return "disk full"
    return err.strerror or first_line(err)


def temp_path_for(path: str | Path, suffix: str = "") -> Path:
    """Reserve the temporary name a file is written under before it is renamed to ``path``.

    The name (``.<name>.tmp-<host>-<pid>-<16 random hex digits><suffix>``) is created here,
    empty, with O_CREAT | O_EXCL | O_NOFOLLOW: a name that already exists -- a planted
    symbolic link, a file of another writer -- is never opened, so a writer never writes
    through a link to a file outside its directory.  The caller writes the reserved file
    (truncating it) and renames it into place, or unlinks it on failure.  OSError when the
    directory is not writable."""
    path = Path(path)
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0)
    for _ in range(32):
        tmp = path.with_name(f".{path.name}{TEMP_MARK}{this_host()}-{os.getpid()}-{secrets.token_hex(8)}{suffix}")
        try:
            fd = os.open(tmp, flags, 0o666)
        except FileExistsError:
            continue
        os.close(fd)
        return tmp
    raise FileExistsError(f"{path}: no free temporary name")  # pragma: no cover - 2^64 names


def stale_temp_files(directory: str | Path) -> list[Path]:
    """Temporary files in ``directory`` left by a writer that died: written on this host by
    a process that no longer exists.  Files of live writers, or of other hosts, are kept."""
    stale = []
    for tmp in Path(directory).glob(f".*{TEMP_MARK}*"):
        owner = tmp.name.rsplit(TEMP_MARK, 1)[1].split("-")
        if len(owner) == 3 and local_writer_dead(owner[0], owner[1]):
            stale.append(tmp)
    return sorted(stale)
