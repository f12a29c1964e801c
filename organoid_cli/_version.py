"""The package version (one place; pyproject.toml, the root package, the run files and the CLI
read it).

``__version__`` is the release number.  :func:`full_version` adds, for a development install
(a git checkout of the source), the commit it runs from as a PEP 440 local label:
``0.3.0+g1a2b3c4d5e6f`` or, with uncommitted changes to tracked files, ``0.3.0+g1a2b3c4d5e6f.dirty``.
An installed wheel (no ``.git`` beside the package) reports ``__version__`` alone.
"""
from __future__ import annotations

import functools
import subprocess
from pathlib import Path

__version__ = "0.3.0"


@functools.lru_cache(maxsize=None)
def commit() -> str:
    """The git commit of the source tree the package was imported from.

    Returns
    -------
    str
        ``g`` + the abbreviated hash (12 hex digits), with ``.dirty`` appended when tracked
        files differ from that commit; ``""`` when the package is not in a git checkout or
        git is unavailable.  Computed once per process.
    """
    root = Path(__file__).resolve().parent.parent
    if not (root / ".git").exists():
        return ""
    try:
        out = subprocess.run(
            ["git", "-C", str(root), "describe", "--always", "--dirty=.dirty", "--abbrev=12",
             "--match", "organoid-no-such-tag"],
            capture_output=True, text=True, timeout=10, check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""
    return f"g{out}" if out else ""


def full_version() -> str:
    """``__version__`` with the commit as a local label for a development install.

    Returns
    -------
    str
        e.g. ``"0.3.0+g1a2b3c4d5e6f"`` (``".dirty"`` appended for uncommitted changes), or
        ``"0.3.0"`` outside a git checkout.
    """
    c = commit()
    return f"{__version__}+{c}" if c else __version__
