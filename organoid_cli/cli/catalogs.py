"""``organoid catalog``: a command group whose first word may be left out.

``organoid catalog build results/NAME`` rebuilds a results directory's catalog (the
command of app.py, registered here as ``build``); ``organoid catalog merge A.csv B.csv
... -o ALL.csv`` merges catalogs (campaign/combine.py).  ``organoid catalog results/NAME``
-- the form from before ``merge`` -- still works: anything that is not a subcommand
name (or --help) is taken as the arguments of ``build``.  :func:`report_reruns` prints
what ``organoid sweep --only`` found about the rows it reran.
"""
from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from typer.core import TyperGroup

from .errors import fail as _fail

#: the subcommand of ``organoid catalog ARGS`` when ARGS does not start with one
DEFAULT_COMMAND = "build"


class DefaultCommandGroup(TyperGroup):
    """A group that runs DEFAULT_COMMAND when its first argument names no subcommand."""

    def parse_args(self, ctx, args):
        if args and args[0] not in self.commands and args[0] not in ("--help", "-h"):
            args = [DEFAULT_COMMAND, *args]
        return super().parse_args(ctx, args)

    def list_commands(self, ctx):  # build first, as the one used most
        return sorted(self.commands, key=lambda name: (name != DEFAULT_COMMAND, name))


catalog_app = typer.Typer(
    name="catalog",
    cls=DefaultCommandGroup,
    no_args_is_help=True,
    help="Catalogs: rebuild a results directory's catalog.csv (build), or merge catalogs (merge). "
         "`organoid catalog RESULTS` (the form before merge) is `organoid catalog build RESULTS`.",
)


@catalog_app.command("merge")
def merge(
    inputs: Annotated[list[Path], typer.Argument(metavar="CATALOG.csv", help="Catalog CSVs to merge (one or more).",
                                                 show_default=False)],
    output: Annotated[Path, typer.Option("--output", "-o", metavar="ALL.csv", help="Merged catalog to write.",
                                         show_default=False)],
) -> None:
    """Merge catalogs by run id: copies of one run collapse to one row, rows that disagree are refused.

    A row with a final status (finished, converged, unstable) wins over a pending, damaged
    or error row of the same run; two final rows must agree on every result column both
    fill (a column one leaves empty is filled from the other; wall_s, created, version,
    file, message, index, replica, refine_level and source may differ: the first input's
    are kept).  Each row's column source names the input it came from.  Rows sorted by
    index, then run id.  Written atomically; nothing is written when an input is bad or
    two rows disagree (one line naming the run id and the column, exit 2).
    """
    from ..campaign.combine import merge_catalogs
    from ..model.spec import SpecError

    if output.suffix.lower() != ".csv":
        raise _fail(f"{output}: output file must end in .csv")
    if output.is_dir():
        raise _fail(f"{output}: is a directory")
    parent = output.parent if str(output.parent) else Path(".")
    if not parent.is_dir():
        raise _fail(f"{output}: directory {parent} does not exist")
    try:
        path, n_read, n_rows = merge_catalogs(inputs, output)
    except SpecError as err:
        raise _fail(str(err)) from None
    typer.echo(f"merged {len(inputs)} catalog(s), {n_read} rows, into {n_rows} runs: wrote {path}")


def report_reruns(checks: list) -> bool:
    """``organoid sweep --only``: print whether each rerun of a run that a --done catalog
    holds reproduces its row (campaign.sweep.reproduction_checks); True if one differs."""
    for rid, where, bad, shared in checks:
        if bad:
            col, here, there = bad[0]
            typer.echo(f"organoid: run {rid} does not reproduce its row of {where}: {len(bad)} of {shared} result "
                       f"columns differ, first {col} ({here} here, {there} there)", err=True)
        else:
            typer.echo(f"run {rid} reproduces its row of {where}: {shared} result columns agree")
    return any(bad for _, _, bad, _ in checks)
