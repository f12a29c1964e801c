"""Redraw the tables of docs/validation that `organoid catalog table` makes.

    python bench/page_tables.py [--check]

A page names its command in backticks or on a code line,
``organoid catalog table docs/validation/NAME.csv --by ...``; the first Markdown table
after that line is the command's output.  This rewrites each such table with what the
command prints from the committed catalog today, so a campaign part that updates a
catalog updates its page's numbers without copying by hand.  ``--check`` only reports
the tables that differ (exit 1 if any); tests/campaign/test_validation_tables.py checks
the same thing.
"""
from __future__ import annotations

import argparse
import re
import shlex
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
VALIDATION = ROOT / "docs" / "validation"
COMMAND = re.compile(r"(organoid catalog table docs/validation/[^`\s]+\.csv[^`\n]*)")


def printed(command: str) -> str:
    """What the command prints (run from the repository root), without the final newline."""
    args = shlex.split(command)[1:]
    exe = [sys.executable, "-c", "from organoid_cli.cli.app import app; app()"]
    done = subprocess.run([*exe, *args], cwd=ROOT, capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"{command}: {done.stderr.strip() or done.stdout.strip()}")
    return done.stdout.rstrip("\n")


def redraw(text: str) -> tuple[str, int]:
    """``text`` with the table after each command replaced; the number of tables changed."""
    lines = text.split("\n")
    changed, i = 0, 0
    while i < len(lines):
        match = COMMAND.search(lines[i])
        i += 1
        if not match:
            continue
        start = i
        while start < len(lines) and not lines[start].startswith("|"):
            start += 1
        end = start
        while end < len(lines) and lines[end].startswith("|"):
            end += 1
        new = printed(match.group(1).strip()).split("\n")
        if lines[start:end] != new:
            lines[start:end] = new
            changed += 1
        i = start + len(new)
    return "\n".join(lines), changed


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only report the tables that differ")
    args = parser.parse_args()
    stale = 0
    for page in sorted(VALIDATION.glob("*.md")):
        text = page.read_text()
        new, changed = redraw(text)
        if changed:
            stale += changed
            print(f"{page.relative_to(ROOT)}: {changed} table(s) {'differ' if args.check else 'redrawn'}")
            if not args.check:
                page.write_text(new)
    return 1 if args.check and stale else 0


if __name__ == "__main__":
    raise SystemExit(main())
