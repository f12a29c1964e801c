"""The one-line error path of the ``organoid`` command: ``organoid: error: <message>`` on
stderr and an exit code (cli.py's table), for the commands' own refusals (:func:`fail`)
and for Click's usage errors (:class:`OneLineErrors`), and the checks that refuse an
output path before any work is done."""
from __future__ import annotations

import os
from pathlib import Path

import typer
from typer.core import TyperCommand, TyperGroup

try:  # typer >= 0.20 carries its own copy of click
    from typer._click import exceptions as click_errors
except ImportError:  # pragma: no cover - older typer on the click package
    from click import exceptions as click_errors


EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2
EXIT_INTERRUPTED = 130


def error_line(message: str) -> None:
    """Print exactly one ``organoid: error: ...`` line to stderr."""
    line = " ".join(str(message).split())
    typer.echo(f"organoid: error: {line}", err=True)


def fail(message: str, code: int = EXIT_BAD_INPUT) -> typer.Exit:
    """Print exactly one error line to stderr; return the Exit to raise."""
    error_line(message)
    return typer.Exit(code)


class OneLineErrors(TyperGroup):
    """The ``organoid`` command group, with Click's usage errors (bad option values,
    missing options or arguments, unknown commands) as the one ``organoid: error:`` line
    and exit 2 instead of Typer's multi-line box."""

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        import sys

        try:
            rv = super().main(args=args, prog_name=prog_name, complete_var=complete_var,
                              standalone_mode=False, **extra)
        except getattr(click_errors, "NoArgsIsHelpError", ()) as err:  # bare `organoid`: the help, as before
            if err.format_message().strip():  # (with rich, making the message printed it already)
                typer.echo(err.format_message())
            rv = EXIT_BAD_INPUT
        except click_errors.UsageError as err:
            where = f" (see '{err.ctx.command_path} --help')" if err.ctx is not None else ""
            error_line(f"{err.format_message()}{where}")
            rv = EXIT_BAD_INPUT
        except click_errors.ClickException as err:
            error_line(err.format_message())
            rv = err.exit_code
        except typer.Abort:
            error_line("aborted")
            rv = EXIT_INTERRUPTED
        except OSError as err:  # a full disk met by a write no command catches itself (a manifest, a catalog)
            line = disk_full_line(err)
            if line is None:
                raise
            error_line(line)
            rv = EXIT_FAILED
        code = rv if isinstance(rv, int) else EXIT_OK
        if not standalone_mode:
            return code
        sys.exit(code)


def disk_full_line(err: OSError) -> str | None:
    """The one line of a write that failed for want of space (ENOSPC, EDQUOT, or the
    file-size limit EFBIG: atomic.write_error), naming the file written; None for any
    other OSError.  The atomic writers have removed their temporary file by then."""
    from ..atomic import write_error

    if write_error(err) != "disk full":
        return None
    return f"{err.filename or 'a file'}: cannot write (disk full)"


class KindsCommand(TyperCommand):
    """A command whose help ends with every figure kind, one line each, from
    :func:`organoid_cli.plot.kinds` (imported only when the help is asked for: the figure
    modules import matplotlib, seconds that no other command should pay)."""

    def format_help(self, ctx, formatter) -> None:
        super().format_help(ctx, formatter)
        from ..plot import kinds

        rows = [(name, (fn.__doc__ or "").strip().splitlines()[0] if fn.__doc__ else "")
                for name, fn in kinds().items()]
        with formatter.section("Kinds"):
            formatter.write_dl(rows)


def check_output(out: Path, force: bool = False) -> None:
    """Refuse an output path before any work is done (exit 2, nothing written): not .h5, a
    directory, an existing file without ``force``, or a folder that cannot be created or
    written.  A missing folder is fine: ``organoid run`` creates it once the run is done."""
    if out.suffix.lower() != ".h5":
        raise fail(f"{out}: output file must end in .h5")
    if out.is_dir():
        raise fail(f"{out}: is a directory")
    if out.exists() and not force:
        raise fail(f"{out}: exists; --force overwrites it")
    parent = out.parent if str(out.parent) else Path(".")
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise fail(f"{out}: {parent} is not a directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise fail(f"{out}: directory {parent} is not writable")


def check_results_target(out: Path) -> None:
    """Refuse a results directory path before any work is done (exit 2, nothing written)."""
    if out.exists() and not out.is_dir():
        raise fail(f"{out}: exists and is not a directory")
    parent = out
    while not parent.exists():
        parent = parent.parent
    if not os.access(parent, os.W_OK | os.X_OK):
        raise fail(f"{out}: {parent} is not writable")


def check_results_source(results: Path) -> None:
    """Refuse a path that is not a readable results directory (campaign.results_dir
    .check_results_dir's one line, exit 2) before a command reads it."""
    from ..campaign.results_dir import check_results_dir
    from ..model.spec import SpecError

    try:
        check_results_dir(results)
    except SpecError as err:
        raise fail(str(err)) from None
