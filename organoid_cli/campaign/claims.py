"""Run claims: two sweeps on one results directory never run the same run twice.

Before a worker starts run X it takes the claim ``runs/.X.claim``: a small JSON file
(host, pid, the process's start time, the claim's time) created with ``O_CREAT | O_EXCL``, which the file system grants
to exactly one process even on a shared (NFS v3+) directory.  A worker that cannot take
the claim leaves the run to its holder.  The claim is released (deleted) when the run
file is written or the worker gives up on it.  A claim whose holder is a process of this
host that no longer exists (a killed sweep), or whose pid now belongs to another process
(its start time is not the recorded one: the pid was reused; or pid 1) is stale: it is taken over, the way stale
temporary files are removed (store.stale_temp_files).  A claim of another host is never
judged from here, with one exception: a claim made for the same sweep invocation (its
``owner`` token, :func:`new_owner`) is an earlier attempt at the run that the backend
has given up on (dask runs a task again only when the worker that had it died, maybe
on another node), so that sweep takes it over wherever it was made.
"""
from __future__ import annotations

import datetime as _dt
import json
import os
from pathlib import Path
from typing import Any

from ..store import local_writer_dead, temp_files_of, this_host

CLAIM_SUFFIX = ".claim"
#: An unreadable claim file (its writer died between creating and filling it) is stale
#: after this many seconds; a live writer fills it within microseconds.
UNREADABLE_STALE_S = 60.0


def claim_path(run_file: str | Path) -> Path:
    """The claim file of a run file: hidden, beside it (``runs/.<id>.claim``)."""
    run_file = Path(run_file)
    return run_file.with_name(f".{run_file.stem}{CLAIM_SUFFIX}")


def read_claim(path: str | Path) -> dict[str, Any] | None:
    """The holder of a claim file ({host, pid, started}), {} if unreadable (being written,
    or damaged), None if there is no claim."""
    try:
        doc = json.loads(Path(path).read_text())
    except FileNotFoundError:
        return None
    except (OSError, ValueError):
        return {}
    return doc if isinstance(doc, dict) else {}


def new_owner() -> str:
    """A token naming one sweep invocation (host, pid, random), written into its claims."""
    import secrets

    return f"{this_host()}-{os.getpid()}-{secrets.token_hex(4)}"


def is_stale(holder: dict[str, Any] | None, path: str | Path | None = None, owner: str | None = None) -> bool:
    """Whether a claim (its holder as read by :func:`read_claim`) is stale: held by a dead
    process of this host, unreadable for more than UNREADABLE_STALE_S (``path`` given), or
    made for the sweep invocation ``owner`` (an attempt its backend gave up on)."""
    if holder is None:
        return False
    if owner is not None and holder.get("owner") == owner:
        return True
    if not holder:
        import time

        try:
            return path is not None and time.time() - Path(path).stat().st_mtime > UNREADABLE_STALE_S
        except OSError:
            return False
    host, pid = str(holder.get("host", "")), holder.get("pid")
    if local_writer_dead(host, pid):
        return True
    return host == this_host() and str(pid).isdigit() and not _same_process(int(pid), holder, path)


def process_start(pid: int) -> int | None:
    """Start time of process ``pid`` in clock ticks since boot (field 22 of
    /proc/<pid>/stat), None where it cannot be read (no /proc, no such process)."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
        return int(text.rsplit(")", 1)[1].split()[19])
    except (OSError, ValueError, IndexError):
        return None


def _boot_time() -> float | None:
    try:
        for line in Path("/proc/stat").read_text().splitlines():
            if line.startswith("btime "):
                return float(line.split()[1])
    except (OSError, ValueError):
        pass
    return None


def _same_process(pid: int, holder: dict[str, Any], path: str | Path | None) -> bool:
    """Whether the live process ``pid`` of this host is the one that made the claim: its
    start time is the recorded ``pid_start``; for a claim without one (an older version),
    the process did not start after the claim file was written.  Pid 1 never holds a
    claim.  True where /proc cannot tell."""
    if pid <= 1:
        return False
    start = process_start(pid)
    if start is None:
        return True
    if isinstance(holder.get("pid_start"), int):
        return holder["pid_start"] == start
    boot = _boot_time()
    try:
        written = Path(path).stat().st_mtime if path is not None else None
    except OSError:
        written = None
    if boot is None or written is None:
        return True
    return boot + start / os.sysconf("SC_CLK_TCK") <= written + 2.0


def claim_age_s(path: str | Path) -> float:
    """Seconds since a claim file was written (0 if it is gone)."""
    import time

    try:
        return max(0.0, time.time() - Path(path).stat().st_mtime)
    except OSError:
        return 0.0


def _create(path: Path, owner: str | None = None) -> bool:
    """Create the claim file exclusively with this process as holder; False if it exists."""
    try:
        fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
    except FileExistsError:
        return False
    started = _dt.datetime.now(_dt.timezone.utc).astimezone().isoformat(timespec="seconds")
    holder = {"host": this_host(), "pid": os.getpid(), "pid_start": process_start(os.getpid()), "started": started}
    if owner is not None:
        holder["owner"] = owner
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(json.dumps(holder))
    except OSError:  # a full disk: no empty claim left behind
        path.unlink(missing_ok=True)
        raise
    return True


def remove_if_stale(path: str | Path, owner: str | None = None) -> dict[str, Any] | None:
    """Delete a claim file whose holder is dead or an abandoned attempt of ``owner`` (read
    again just before, so that a claim taken over by another process meanwhile is kept);
    the holder it named if it was deleted, else None."""
    path = Path(path)
    holder = read_claim(path)
    if not is_stale(holder, path, owner) or read_claim(path) != holder:
        return None
    try:
        path.unlink()
    except FileNotFoundError:
        pass
    return holder


def holder_temp_files(run_file: str | Path, holder: dict[str, Any]) -> list[Path]:
    """The temporary files of ``run_file`` written by the process a claim names
    (``.<name>.tmp-<host>-<pid>-*``): the partial run file a killed holder left, since
    the run file is streamed to its temporary name while the run goes.  Nothing for a
    holder without host and pid, or for this very process."""
    host, pid = str(holder.get("host", "")), str(holder.get("pid", ""))
    if not host or not pid.isdigit() or (host == this_host() and int(pid) == os.getpid()):
        return []
    return temp_files_of(run_file, host, pid)


def take_claim(run_file: str | Path, owner: str | None = None) -> bool:
    """Claim a run for this process, for the sweep invocation ``owner``: True if it is
    ours now (a stale claim is taken over, and the partial run file its holder left --
    on any host, for a claim of the same invocation -- is deleted), False if a live
    process (or one of another host, for another invocation) holds it."""
    path = claim_path(run_file)
    if _create(path, owner):
        return True
    holder = remove_if_stale(path, owner)
    if holder is None or not _create(path, owner):
        return False
    for tmp in holder_temp_files(run_file, holder):
        tmp.unlink(missing_ok=True)
    return True


def release_claim(run_file: str | Path) -> None:
    """Give up this process's claim of a run (no error if there is none; another
    process's claim is left alone)."""
    path = claim_path(run_file)
    holder = read_claim(path)
    if holder and holder.get("host") == this_host() and holder.get("pid") == os.getpid():
        path.unlink(missing_ok=True)


def claim_files(directory: str | Path) -> list[Path]:
    """Every claim file in a runs directory."""
    return sorted(Path(directory).glob(f".*{CLAIM_SUFFIX}"))


def stale_claims(directory: str | Path) -> list[Path]:
    """The claim files in ``directory`` held by dead processes of this host."""
    return [p for p in claim_files(directory) if is_stale(read_claim(p), p)]
