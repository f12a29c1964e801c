"""``organoid catalog``: a command group whose first word may be left out.

``organoid catalog build results/NAME`` rebuilds a results directory's catalog (the
command of app.py, registered here as ``build``); ``organoid catalog merge A.csv B.csv
... -o ALL.csv`` merges catalogs (campaign/combine.py); ``organoid catalog table
CATALOG --by COLUMN`` prints grouped statistics (campaign/summary.py).  ``organoid catalog results/NAME``
-- the form from before ``merge`` -- still works: anything that is not a subcommand
name (or --help) is taken as the arguments of ``build``.  :func:`report_reruns` prints
what ``organoid sweep --only`` found about the rows it reran.
"""
from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer
from typer.core import TyperGroup

from .choices import TableFormat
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
    help="Catalogs: rebuild a results directory's catalog.csv (build), merge catalogs (merge), or "
         "print grouped statistics (table). `organoid catalog RESULTS` (the form before merge) is "
         "`organoid catalog build RESULTS`.",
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


@catalog_app.command("table")
def table(
    path: Annotated[Path, typer.Argument(metavar="CATALOG", help="A catalog CSV or a results directory.",
                                         show_default=False)],
    by: Annotated[list[str], typer.Option("--by", metavar="COLUMN",
                                          help="Group by this catalog column (repeatable, or comma-separated).",
                                          show_default=False)],
    value: Annotated[Optional[list[str]], typer.Option(
        "--value", metavar="COLUMN", help="Summarise this numeric column: mean +- s.d. and range (repeatable, "
                                          "or comma-separated).", show_default=False)] = None,
    where: Annotated[Optional[list[str]], typer.Option(
        "--where", metavar="COLUMN=VALUE", help="Only rows with this value (repeatable; numbers compare as numbers).",
        show_default=False)] = None,
    include_nonphysical: Annotated[bool, typer.Option(
        "--include-nonphysical", help="Keep self-overlapping and non-physical shapes in the statistics.")] = False,
    decimals: Annotated[int, typer.Option("--decimals", min=0, max=12, metavar="N",
                                          help="Decimals of the Markdown numbers.")] = 3,
    fmt: Annotated[TableFormat, typer.Option("--format", help="Markdown for a page, CSV for a program.")] =
        TableFormat("markdown"),
    output: Annotated[Optional[Path], typer.Option("--output", "-o", metavar="FILE",
                                                   help="Write the table here (atomically) instead of printing it.",
                                                   show_default=False)] = None,
) -> None:
    """Grouped statistics of a catalog: runs, unstable, shapes, the kept (physical) ones,
    mean +- s.d. and range of each --value over them, the label mix and core-hours.

    Example: organoid catalog table docs/validation/fig2a.csv --by k_t1 --value energy

    A run made twice under two run ids (one final_digest) counts once.  Nothing is
    written when the catalog or an option is bad (one line naming it, exit 2).
    """
    from ..campaign.results_dir import write_text_atomically
    from ..campaign.summary import csv_table, group_table, markdown_table, parse_where, read_catalog, select_rows
    from ..model.spec import SpecError

    def split(items):
        return [part.strip() for item in items or [] for part in str(item).split(",") if part.strip()]

    if output is not None:
        if output.is_dir():
            raise _fail(f"{output}: is a directory")
        parent = output.parent if str(output.parent) else Path(".")
        if not parent.is_dir():
            raise _fail(f"{output}: directory {parent} does not exist")
    by_cols, values = split(by), split(value)
    try:
        df = select_rows(read_catalog(path), parse_where(where or []))
        stats = group_table(df, by_cols, values, include_nonphysical)
    except SpecError as err:
        raise _fail(str(err)) from None
    text = csv_table(stats) if fmt.value == "csv" else markdown_table(stats, by_cols, values, decimals) + "\n"
    if output is None:
        typer.echo(text, nl=False)
    else:
        write_text_atomically(output, text)
        typer.echo(f"wrote {output} ({len(stats)} groups)")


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
