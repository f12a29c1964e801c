"""The generated reference pages (docs/_ext/organoid_ref.py) follow the code: every spec
field has its row, a new field gets one with no hand edit, every command its help, and the
run file page is the store's own schema, the one the writer writes."""
from __future__ import annotations

import sys
from pathlib import Path

import h5py
from pydantic import Field

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "docs" / "_ext"))

import organoid_ref  # noqa: E402

from organoid_cli import store  # noqa: E402
from organoid_cli.model.spec import ModelParams, RunSpec  # noqa: E402


def _leaves(model, prefix=""):
    out = []
    for name, field in model.model_fields.items():
        sub = organoid_ref._sub_model(field.annotation)
        out += _leaves(sub, f"{prefix}{name}.") if sub is not None else [f"{prefix}{name}"]
    return out


def test_every_spec_field_has_its_row_with_type_default_bounds_and_description():
    rows = {r[0].strip("`"): r for r in organoid_ref.field_rows(RunSpec)}
    assert sorted(rows) == sorted(_leaves(RunSpec))
    name, kind, default, bounds, desc = rows["model.alpha"]
    assert (kind, default, bounds) == ("float", "`1.2`", ">= 0.0") and "apical tension" in desc
    assert rows["protocol.integrator"][1] == "`euler` \\| `lumen_implicit`"
    page = organoid_ref.spec_page()
    assert "| `model.n_cells` | int | `300` | >= 12 |" in page and "## Sweep spec" in page


def test_a_new_field_adds_its_row():
    class Extended(ModelParams):
        stiffness: float = Field(2.5, gt=0.0, le=10.0, description="a field added later")

    class Spec(RunSpec):
        model: Extended = Field(default_factory=Extended)

    rows = {r[0]: r for r in organoid_ref.field_rows(Spec)}
    assert rows["`model.stiffness`"][1:] == ("float", "`2.5`", "> 0.0, <= 10.0", "a field added later")


def test_cli_page_has_every_command():
    import typer.main

    from organoid_cli.cli.app import app

    page = organoid_ref.cli_page()
    for name in typer.main.get_command(app).commands:
        assert f"## organoid {name}\n" in page
    assert "Usage: organoid plot" in page and "phase-diagram" in page


def test_store_page_is_the_schema_the_writer_writes(tmp_path):
    from organoid_cli.model.spec import spec_from_dict
    from organoid_cli.simulate import SimulationResult
    import numpy as np

    cube = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    rings = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]]
    res = SimulationResult(status="finished", message="", apical=cube, basal=2 * cube,
                           cell_ptr=np.arange(0, 25, 4, dtype=np.int64), cell_verts=np.array(sum(rings, [])),
                           trace={"t": np.array([0.0])}, steps=1, wall_s=0.0, rules={})
    path = store.write_run(tmp_path / "r.h5", spec_from_dict({}), res)
    with h5py.File(path) as f:
        attrs = set(f.attrs)
        final = {k: f["final"][k].dtype for k in f["final"]}
    schema_attrs = {p[1:] for p, kind, _, _ in store.SCHEMA if kind == "attr"}
    assert attrs == schema_attrs
    assert final == {k: store.SHAPE_DTYPES[k] for k in store.SHAPE_KEYS}
    page = organoid_ref.schema_page()
    assert all(f"| `{p}` |" in page for p, *_ in store.SCHEMA)


def test_validation_page_includes_the_index_once_it_exists(tmp_path):
    assert "being built" in organoid_ref.validation_page(tmp_path)
    (tmp_path / "validation").mkdir()
    (tmp_path / "validation" / "README.md").write_text("# Validation index\n")
    assert "{include} validation/README.md" in organoid_ref.validation_page(tmp_path)
