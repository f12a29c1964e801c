"""Every figure of docs/validation that its page says is drawn from a committed catalog
(`organoid plot KIND docs/validation/NAME.csv ...` in a page) redraws from that catalog:
the command of the page, run through the CLI into a temporary file, exits 0 and writes
an image.  So the evidence stays reproducible from what is committed, and a change of a
plot kind that breaks a committed catalog fails here."""
from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest
from typer.testing import CliRunner

from organoid_cli.cli.app import app

ROOT = Path(__file__).resolve().parents[2]
VALIDATION = ROOT / "docs" / "validation"
#: a plot command from a committed catalog, inline (in backticks) or on a code line
COMMAND = re.compile(r"(organoid plot [a-z-]+ docs/validation/[^`\s]+\.csv[^`\n]*)")


#: a page line that makes a catalog of docs/validation (the recipe of a campaign to come)
MAKES = re.compile(r"(?:cp|-o) \S+ ?(docs/validation/[^`\s]+\.csv)|(?:cp|-o) (docs/validation/[^`\s]+\.csv)")


def page_commands() -> list[tuple[str, str]]:
    """(page, command) of every plot command in a page that draws from a committed
    catalog, leaving out a catalog that the page itself says how to make and that is
    not committed yet (a campaign's recipe before its first part)."""
    out = []
    for page in sorted(VALIDATION.glob("*.md")):
        text = page.read_text()
        made = {m for pair in MAKES.findall(text) for m in pair if m}
        for command in sorted(set(COMMAND.findall(text))):
            catalog = command.split()[3]
            if catalog in made and not (ROOT / catalog).is_file():
                continue
            out.append((page.name, command.strip()))
    return out


COMMANDS = page_commands()


def test_the_pages_draw_from_catalogs():
    assert len(COMMANDS) >= 10
    kinds = {c.split()[2] for _, c in COMMANDS}
    assert {"phase-diagram", "reduced-volume", "defect-correlations", "thickness"} <= kinds


@pytest.mark.parametrize("page, command", COMMANDS, ids=[f"{p}:{c.split()[2]}" for p, c in COMMANDS])
def test_a_validation_figure_redraws_from_its_committed_catalog(page, command, tmp_path, monkeypatch):
    args = shlex.split(command)[1:]
    if "-o" in args:  # the page's own figure stays as committed; draw a copy
        i = args.index("-o")
        del args[i:i + 2]
    catalog = ROOT / args[2]
    assert catalog.is_file(), f"{page} draws from {args[2]}, which is not committed"
    out = tmp_path / "figure.png"
    monkeypatch.chdir(ROOT)
    result = CliRunner().invoke(app, [*args, "-o", str(out)])
    assert result.exit_code == 0, f"{page}: {command}: {result.output}"
    assert out.is_file() and out.stat().st_size > 5000
