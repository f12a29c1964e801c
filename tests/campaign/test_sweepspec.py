"""Sweep specs: safe expressions, deterministic expansion, ids, replicas, shards."""
import pytest

from organoid_cli.campaign.expressions import Expression, ExpressionError
from organoid_cli.model.spec import SpecError, run_id
from organoid_cli.campaign.sweepspec import SweepSpec, expand_sweep, load_sweep, parse_shard, replica_seed, shard

BASE = {"model": {"n_cells": 100, "lumen_rescaling": True, "v_lumen": None},
        "protocol": {"t_pre": 1.0, "t_max": 10.0}}
DATA = {"model": {"alpha": 0.7, "beta": 0.5}, "activity": {"k_t1": 0.0}}


@pytest.mark.parametrize("text, value", [
    ("model.alpha + model.beta <= 2.6", True),
    ("model.alpha + model.beta > 1.2 + 1e-12", False),
    ("activity.k_t1 == 0 and not model.alpha > 1", True),
    ("abs(model.alpha - model.beta) < 0.3 or model.beta ** 2 > 1", True),
    ("min(model.alpha, model.beta) == 0.5", True),
    ("0.4 < model.beta < 0.6 < model.alpha", True),
])
def test_expressions_evaluate(text, value):
    assert Expression(text).evaluate(DATA) is value


@pytest.mark.parametrize("text", [
    "__import__('os').system('true')", "model.alpha.__class__", "[1, 2]", "lambda: 1",
    "open('x')", "model.alpha if 1 else 2", "model.alpha +",
])
def test_expressions_refuse_anything_else(text):
    with pytest.raises(ExpressionError):
        Expression(text).evaluate(DATA)


def test_expression_names_unknown_field():
    with pytest.raises(ExpressionError, match="unknown field model.gamma"):
        Expression("model.gamma > 1").evaluate(DATA)


def _sweep(**kw):
    data = {"base": BASE, "axes": {"model.alpha": {"start": 0.5, "stop": 1.0, "step": 0.1},
                                   "model.beta": [0.3, 0.5]}}
    data.update(kw)
    return SweepSpec.model_validate(data)


def test_expansion_is_a_deterministic_grid_with_content_ids():
    runs = expand_sweep(_sweep())
    assert len(runs) == 12
    assert [r.point["model.alpha"] for r in runs[:4]] == [0.5, 0.5, 0.6, 0.6]  # last axis fastest
    assert [r.point["model.beta"] for r in runs[:2]] == [0.3, 0.5]
    assert [r.index for r in runs] == list(range(12))
    again = expand_sweep(_sweep())
    assert [r.run_id for r in runs] == [r.run_id for r in again]
    assert len({r.run_id for r in runs}) == 12
    r = runs[3]
    assert r.spec.model.alpha == pytest.approx(0.6) and r.spec.model.beta == 0.5
    assert r.run_id == run_id(r.spec)
    assert runs[11].spec.model.alpha == 1.0  # inclusive stop, no 0.9999999 drift


def test_constraints_and_conditional_overrides():
    runs = expand_sweep(_sweep(constraints=["model.alpha + model.beta <= 1.2"],
                               overrides=[{"when": "model.beta < 0.4", "set": {"protocol.t_max": 20.0}}]))
    pairs = [(r.spec.model.alpha, r.spec.model.beta) for r in runs]
    assert all(a + b <= 1.2 + 1e-12 for a, b in pairs) and len(pairs) == 8  # 5 at beta 0.3, 3 at 0.5
    for r in runs:
        assert r.spec.protocol.t_max == (20.0 if r.spec.model.beta < 0.4 else 10.0)


def test_replicas_get_derived_seeds_shared_across_points():
    runs = expand_sweep(_sweep(replicas=3, sweep_seed=7))
    assert len(runs) == 36
    seeds = [r.seed for r in runs[:3]]
    assert seeds == [replica_seed(7, i) for i in range(3)] and len(set(seeds)) == 3
    assert [r.seed for r in runs[3:6]] == seeds  # same replica index, same seed
    other = expand_sweep(_sweep(replicas=3, sweep_seed=8))
    assert {r.seed for r in other}.isdisjoint(seeds)


def test_shards_are_disjoint_and_cover_the_sweep():
    runs = expand_sweep(_sweep(replicas=2))
    for n in (1, 3, 5, 24, 30):
        parts = [shard(runs, i, n) for i in range(1, n + 1)]
        ids = [r.run_id for part in parts for r in part]
        assert sorted(ids) == sorted(r.run_id for r in runs) and len(ids) == len(set(ids))
        assert max(map(len, parts)) - min(map(len, parts)) <= 1
    assert parse_shard("2/8") == (2, 8)
    for bad in ("0/4", "5/4", "a/b", "3"):
        with pytest.raises(SpecError, match="--shard"):
            parse_shard(bad)


@pytest.mark.parametrize("kw, message", [
    ({"axes": {"model.alfa": [0.1]}}, "axes \\(model.alfa=0.1\\): model.alfa: unknown key"),
    ({"axes": {"model.alpha": ["x"]}}, "model.alpha"),
    ({"axes": {"model.alpha": []}}, "axes.model.alpha: no values"),
    ({"constraints": ["import os"]}, "constraints"),
    ({"axes": {"model.alpha": [0.5, 0.5]}}, "same spec"),
])
def test_bad_sweeps_raise_one_line_errors(kw, message):
    with pytest.raises(SpecError, match=message) as err:
        expand_sweep(_sweep(**kw))
    assert "\n" not in str(err.value)


def test_load_sweep_reads_a_base_file_next_to_it(tmp_path):
    (tmp_path / "base.yaml").write_text("model: {n_cells: 100, lumen_rescaling: true, v_lumen: null}\n")
    (tmp_path / "s.yaml").write_text("base: base.yaml\naxes: {model.alpha: [0.6, 0.8]}\n")
    sweep, where = load_sweep(tmp_path / "s.yaml")
    runs = expand_sweep(sweep, where)
    assert [r.spec.model.alpha for r in runs] == [0.6, 0.8] and runs[0].spec.model.n_cells == 100
    (tmp_path / "bad.yaml").write_text("base: missing.yaml\n")
    with pytest.raises(SpecError, match="base: .*missing.yaml: no such run spec file"):
        expand_sweep(*load_sweep(tmp_path / "bad.yaml"))
    with pytest.raises(SpecError, match="no such sweep file"):
        load_sweep(tmp_path / "nope.yaml")


def test_zipped_axis_varies_fields_together():
    runs = expand_sweep(SweepSpec.model_validate({
        "base": BASE, "axes": {"model.n_cells": [100, 200],
                               "model.alpha, model.beta": [[0.7, 0.5], [1.1, 0.5], [0.5, 1.1]]}}))
    assert [(r.spec.model.n_cells, r.spec.model.alpha, r.spec.model.beta) for r in runs] == [
        (100, 0.7, 0.5), (100, 1.1, 0.5), (100, 0.5, 1.1), (200, 0.7, 0.5), (200, 1.1, 0.5), (200, 0.5, 1.1)]
    assert runs[1].point == {"model.n_cells": 100, "model.alpha": 1.1, "model.beta": 0.5}
    for bad in ([[0.7]], [0.7, 0.5]):
        with pytest.raises(SpecError, match="every value must be a list of 2 values"):
            expand_sweep(SweepSpec.model_validate({"base": BASE, "axes": {"model.alpha,model.beta": bad}}))


def test_constraints_see_the_replica_index():
    runs = expand_sweep(_sweep(replicas=3, axes={"activity.k_t1": [0.0, 100.0]}, set={"activity.profile": "linear"},
                               constraints=["activity.k_t1 > 0 or replica == 0"]))
    assert [(r.spec.activity.k_t1, r.replica) for r in runs] == [(0.0, 0), (100.0, 0), (100.0, 1), (100.0, 2)]


def test_adding_replicas_keeps_the_existing_runs():
    one = expand_sweep(_sweep(replicas=1, sweep_seed=3))
    two = expand_sweep(_sweep(replicas=2, sweep_seed=3))
    assert [r.run_id for r in one] == [r.run_id for r in two if r.replica == 0]
    assert {r.seed for r in one} == {replica_seed(3, 0)}
    fixed = expand_sweep(_sweep(axes={"seed": [5, 6]}, replicas=1))
    assert [r.seed for r in fixed] == [5, 6]  # an axis over the seed wins


def test_overrides_apply_before_validation():
    """A point that is invalid as given (profile none with k > 0) made valid by an override."""
    runs = expand_sweep(_sweep(axes={"activity.k_t1": [0.0, 100.0]},
                               overrides=[{"when": "activity.k_t1 > 0", "set": {"activity.profile": "linear"}}]))
    assert [(r.spec.activity.k_t1, r.spec.activity.profile) for r in runs] == [(0.0, "none"), (100.0, "linear")]
    with pytest.raises(SpecError, match="^overrides: "):
        expand_sweep(_sweep(overrides=[{"when": "model.nope > 1", "set": {}}]))
    with pytest.raises(SpecError, match="^overrides: "):
        expand_sweep(_sweep(overrides=[{"when": "import os", "set": {}}]))


def test_replicas_option_runs_a_campaign_in_parts(tmp_path):
    """--replicas N: the first N replicas of every point, with the run ids and seeds they
    have in the full sweep (constraints on ``replica`` still apply); a later, larger N
    adds replicas and keeps the first; a bad count is one SpecError line."""
    import yaml

    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump({"base": BASE, "axes": {"activity.k_t1": [0.0, 50.0]}, "replicas": 6,
                                    "overrides": [{"when": "activity.k_t1 > 0", "set": {"activity.profile": "constant"}}],
                                    "constraints": ["activity.k_t1 > 0 or replica == 0"]}))
    full = expand_sweep(*load_sweep(path))
    assert len(full) == 1 + 6
    for n in (1, 3, 6, 8):
        part = expand_sweep(*load_sweep(path, replicas=n))
        assert [(r.run_id, r.replica) for r in part if r.replica < 6] == \
            [(r.run_id, r.replica) for r in full if r.replica < n]
        assert len(part) == 1 + n
    assert {r.spec.seed for r in expand_sweep(*load_sweep(path, replicas=2))} == {replica_seed(0, 0), replica_seed(0, 1)}
    with pytest.raises(SpecError, match=r"^--replicas 0: .*replicas"):
        load_sweep(path, replicas=0)
