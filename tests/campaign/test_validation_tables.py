"""Every table of docs/validation that its page says `organoid catalog table` makes from a
committed catalog is what that command prints today: the command of the page, run
through the CLI, prints a Markdown table whose lines stand in the page, in order and
unbroken.  So a page's numbers can be regenerated from what is committed, and a page
left behind by its catalog (a campaign part added, the table not redrawn) fails here."""
from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest
from typer.testing import CliRunner

from organoid_cli.cli.app import app

ROOT = Path(__file__).resolve().parents[2]
VALIDATION = ROOT / "docs" / "validation"
#: a table command from a committed catalog, inline (in backticks) or on a code line
COMMAND = re.compile(r"(organoid catalog table docs/validation/[^`\s]+\.csv[^`\n]*)")


def page_tables() -> list[tuple[str, str]]:
    """(page, command) of every catalog-table command in a page."""
    return [(page.name, command.strip()) for page in sorted(VALIDATION.glob("*.md"))
            for command in sorted(set(COMMAND.findall(page.read_text())))]


TABLES = page_tables()


def test_the_campaign_pages_make_their_tables_with_the_command():
    pages = {page for page, _ in TABLES}
    assert {"fig2a.md", "suppfig5.md"} <= pages


@pytest.mark.parametrize("page, command", TABLES, ids=[f"{p}:{i}" for i, (p, _) in enumerate(TABLES)])
def test_a_page_table_is_what_its_command_prints_from_the_committed_catalog(page, command, monkeypatch):
    args = shlex.split(command)[1:]
    assert "-o" not in args and "--output" not in args, f"{page}: {command}: the page shows the printed table"
    assert (ROOT / args[2]).is_file(), f"{page} makes a table from {args[2]}, which is not committed"
    monkeypatch.chdir(ROOT)
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, f"{page}: {command}: {result.output}"
    printed = result.output.strip()
    assert printed.startswith("|"), f"{page}: {command}: not a Markdown table"
    assert printed in (VALIDATION / page).read_text(), (
        f"{page}: the table under `{command}` is not what the command prints from the committed catalog; "
        f"it prints:\n{printed}")
