"""Reference pages generated from the code at build time, so they cannot drift.

- ``reference/spec.md``: every field of the run spec and of the sweep spec, walked from
  the pydantic models' ``model_fields``: dotted name, type, default, bounds, description.
  A new field gets its row with no hand edit.
- ``reference/cli.md``: the ``--help`` of every command, from the Typer app itself.
- ``reference/store_schema.md``: the run file layout, ``organoid_cli.store.SCHEMA``.
- ``validation.md``: the validation index ``validation/README.md`` if it exists, else a
  page that says the index is being built.
"""
from __future__ import annotations

import typing
from pathlib import Path

from pydantic import BaseModel


def _type_name(annotation) -> str:
    origin = typing.get_origin(annotation)
    if origin is typing.Literal:
        return " \\| ".join(f"`{a}`" for a in typing.get_args(annotation))
    args = typing.get_args(annotation)
    if args:
        inner = [_type_name(a) for a in args if a is not type(None)]
        name = getattr(origin, "__name__", str(origin)).replace("UnionType", "").replace("Union", "")
        text = " or ".join(inner) if not name or name in ("Optional",) else f"{name}[{', '.join(inner)}]"
        return text + (" or null" if type(None) in args else "")
    return getattr(annotation, "__name__", str(annotation)).replace("|", "\\|")


def _bounds(field) -> str:
    out = []
    for m in field.metadata:
        for attr, sym in (("ge", ">="), ("gt", ">"), ("le", "<="), ("lt", "<")):
            value = getattr(m, attr, None)
            if value is not None:
                out.append(f"{sym} {value}")
    return ", ".join(out)


def _default(field) -> str:
    if field.default_factory is not None:
        value = field.default_factory()
        if isinstance(value, BaseModel):
            return "(section)"
        return f"`{value!r}`"
    return f"`{field.default!r}`" if field.default is not None else "`null`"


def _sub_model(annotation):
    for a in (annotation, *typing.get_args(annotation)):
        if isinstance(a, type) and issubclass(a, BaseModel):
            return a
    return None


def field_rows(model: type[BaseModel], prefix: str = "") -> list[tuple[str, str, str, str, str]]:
    """(dotted name, type, default, bounds, description) of every field, sections recursed."""
    rows = []
    for name, field in model.model_fields.items():
        sub = _sub_model(field.annotation)
        dotted = f"{prefix}{name}"
        if sub is not None and typing.get_origin(field.annotation) is None:
            rows += field_rows(sub, dotted + ".")
        else:
            desc = " ".join((field.description or "").split()).replace("|", "\\|")
            rows.append((f"`{dotted}`", _type_name(field.annotation), _default(field), _bounds(field), desc))
    return rows


def _table(rows) -> str:
    head = "| field | type | default | bounds | description |\n|---|---|---|---|---|\n"
    return head + "".join("| " + " | ".join(r) + " |\n" for r in rows)


def spec_page() -> str:
    from organoid_cli.campaign.sweepspec import SweepSpec
    from organoid_cli.model.spec import RunSpec

    return ("# Spec reference\n\nGenerated from the pydantic models (`organoid_cli.model.spec.RunSpec`, "
            "`organoid_cli.campaign.sweepspec.SweepSpec`) when the documentation is built.\n\n"
            "## Run spec\n\n" + _table(field_rows(RunSpec)) + "\n## Sweep spec\n\n" + _table(field_rows(SweepSpec)))


def cli_page() -> str:
    import typer.main
    from typer.testing import CliRunner

    from organoid_cli.cli.app import app

    runner = CliRunner()
    parts = ["# Command reference\n\nThe `--help` of every command, generated from the command line itself.\n"]
    out = runner.invoke(app, ["--help"], prog_name="organoid", terminal_width=100).stdout
    parts.append(f"## organoid\n\n```text\n{out}```\n")
    for name, command in typer.main.get_command(app).commands.items():
        out = runner.invoke(app, [name, "--help"], prog_name="organoid", terminal_width=100).stdout
        parts.append(f"## organoid {name}\n\n```text\n{out}```\n")
        subs = command.list_commands(None) if hasattr(command, "list_commands") else []
        for sub in subs:  # a group (organoid catalog): each subcommand too, in the group's --help order
            out = runner.invoke(app, [name, sub, "--help"], prog_name="organoid", terminal_width=100).stdout
            parts.append(f"### organoid {name} {sub}\n\n```text\n{out}```\n")
    return "\n".join(parts)


def schema_page() -> str:
    from organoid_cli.store import SCHEMA

    rows = "".join(f"| `{p}` | {kind} | {t} | {d.replace('|', chr(92) + '|')} |\n" for p, kind, t, d in SCHEMA)
    return "| path | kind | type | description |\n|---|---|---|---|\n" + rows


def validation_page(docs: Path) -> str:
    if (docs / "validation" / "README.md").is_file():
        return ("# Validation\n\n```{include} validation/README.md\n:heading-offset: 1\n```\n\n"
                "```{toctree}\n:hidden:\n:glob:\n\nvalidation/*\n```\n")
    return ("# Validation\n\nThe index of the comparisons with the paper, figure by figure, is being built "
            "(`docs/validation/README.md`). The studies so far:\n\n"
            "```{toctree}\n:glob:\n:maxdepth: 1\n\nvalidation/*\n```\n")


def _write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.is_file() or path.read_text() != text:  # untouched pages are not rebuilt
        path.write_text(text)


def generate(app) -> None:
    docs = Path(app.srcdir)
    _write(docs / "reference" / "spec.md", spec_page())
    _write(docs / "reference" / "cli.md", cli_page())
    _write(docs / "reference" / "store_schema.md", schema_page())
    _write(docs / "validation.md", validation_page(docs))


def setup(app):
    app.connect("builder-inited", generate)
    return {"parallel_read_safe": True, "version": "1"}
