"""The ``organoid`` command line: the Typer app (:mod:`.app`) and its one-line errors
(:mod:`.errors`).  Thin: every command calls the library."""
from .app import app

__all__ = ["app"]
