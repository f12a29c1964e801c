"""Files written whole or not at all: reserved temporary names, durable writes, and the
writers of this host (a temporary name and a claim carry the writer's host and pid).

Every atomic write of the package -- run files (store), catalogs and manifests
(campaign), report pages and assets, figures, VTK -- reserves its temporary name with
:func:`temp_path_for`, writes it, flushes it and renames it into place; HDF5 files go
through :class:`AtomicHDF5`, which writes them straight to the disk with plain writes.  These names are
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


def temp_files_of(path: str | Path, host: str, pid: Any) -> list[Path]:
    """The temporary names of ``path`` (:func:`temp_path_for`) reserved by process ``pid``
    of ``host``: what that writer left if it was killed while writing ``path``."""
    from glob import escape

    path = Path(path)
    return sorted(path.parent.glob(f".{escape(path.name)}{TEMP_MARK}{escape(str(host))}-{pid}-*"))


def stale_temp_files(directory: str | Path) -> list[Path]:
    """Temporary files in ``directory`` left by a writer that died: written on this host by
    a process that no longer exists.  Files of live writers, or of other hosts, are kept."""
    stale = []
    for tmp in Path(directory).glob(f".*{TEMP_MARK}*"):
        owner = tmp.name.rsplit(TEMP_MARK, 1)[1].split("-")
        if len(owner) == 3 and local_writer_dead(owner[0], owner[1]):
            stale.append(tmp)
    return sorted(stale)


class DiskImage:
    """A reserved temporary file as HDF5 sees it through h5py's file-object driver.

    HDF5 writes with this object's plain ``write``, so a full disk (ENOSPC, EDQUOT, or
    EFBIG of a file-size limit) is an OSError here and never a failure inside HDF5's own
    cache flush, which would crash the process at exit.  The first failed write is kept in
    ``error`` and every later write is dropped (the position still moves on), so the HDF5
    file closes cleanly; its owner then discards the file and raises the error.  Memory:
    HDF5's caches only (a few MiB), whatever the size of the file."""

    def __init__(self, path: Path):
        self._fh = open(path, "r+b", buffering=0)
        self.error: OSError | None = None

    def write(self, data) -> int:
        view = memoryview(data).cast("B")
        if self.error is None:
            try:
                done = 0
                while done < len(view):
                    done += self._fh.write(view[done:])
                return len(view)
            except OSError as err:
                self.error = err
                self._fh.seek(len(view) - done, os.SEEK_CUR)
                return len(view)
        self._fh.seek(len(view), os.SEEK_CUR)
        return len(view)

    def readinto(self, buffer) -> int:
        return self._fh.readinto(buffer)

    def read(self, size: int = -1) -> bytes:
        return self._fh.read(size)

    def seek(self, offset: int, whence: int = os.SEEK_SET) -> int:
        return self._fh.seek(offset, whence)

    def tell(self) -> int:
        return self._fh.tell()

    def truncate(self, size: int | None = None) -> int:
        if self.error is None:
            try:
                return self._fh.truncate(size)
            except OSError as err:
                self.error = err
        return self._fh.tell() if size is None else size

    def flush(self) -> None:
        """Nothing to do: the file is unbuffered, so every write has reached the system."""

    def sync_and_close(self) -> None:
        """fsync (a failure of it counts as a failed write), then close."""
        try:
            if self.error is None:
                os.fsync(self._fh.fileno())
        except OSError as err:
            self.error = err
        finally:
            self._fh.close()


class AtomicHDF5:
    """An HDF5 file written under a reserved temporary name and renamed into place whole.

    ``open()`` reserves the name (:func:`temp_path_for`: a planted link or another
    writer's file is never opened) and returns the h5py.File, written straight to the
    disk; ``commit()`` closes, flushes and renames it over ``path``; ``discard()`` (also on
    any error) closes and unlinks it, leaving an existing file at ``path`` untouched.  A
    failed write, or a missing directory, becomes ``error("<path>: cannot <verb> (disk full)")``
    (the store passes its own error class)."""

    def __init__(self, path: Path, verb: str = "write", error: type[Exception] = RuntimeError):
        self.path, self.verb, self.error = path, verb, error
        self.tmp: Path | None = None
        self._image: DiskImage | None = None
        self.file = None  # the h5py.File while open

    def open(self, mode: str = "w", copy_of: Path | None = None) -> h5py.File:
        import h5py  # here: the other writers of this module need no HDF5

        if not self.path.parent.is_dir():
            raise self.error(f"{self.path}: directory {self.path.parent} does not exist")
        try:
            self.tmp = temp_path_for(self.path)
            if copy_of is not None:
                import shutil

                with open(copy_of, "rb") as src, open(self.tmp, "r+b") as dst:
                    shutil.copyfileobj(src, dst, 1 << 20)
            self._image = DiskImage(self.tmp)
            self.file = h5py.File(self._image, mode, track_order=True) if mode == "w" else h5py.File(self._image, mode)
        except BaseException as err:
            self.discard()
            self._raise(err)
        return self.file

    def check(self) -> None:
        """Raise (and discard the file) as soon as a write has failed."""
        if self._image is not None and self._image.error is not None:
            err = self._image.error
            self.discard()
            self._raise(err)

    def commit(self) -> Path:
        try:
            self.file.close()
            self.file = None
            self._image.sync_and_close()
            self.check()
            os.replace(self.tmp, self.path)
        except BaseException as err:
            error = self._image.error if self._image is not None and self._image.error is not None else err
            self.discard()
            self._raise(error)
        self.tmp = None
        fsync_path(self.path.parent)
        return self.path

    def discard(self) -> None:
        for close in (getattr(self.file, "close", None), getattr(self._image, "sync_and_close", None)):
            try:
                if close is not None:
                    close()
            except Exception:
                pass
        self.file = None
        if self.tmp is not None:
            self.tmp.unlink(missing_ok=True)
            self.tmp = None

    def _raise(self, err: BaseException):
        if isinstance(err, OSError):
            raise self.error(f"{self.path}: cannot {self.verb} ({write_error(err)})") from None
        raise err
