"""Fuzz test (issue 16, item 17): generated run specs, ``--set`` values, sweep specs and
constraint expressions either validate or are refused in one line (exit 2), within a
time and memory bound, writing nothing.

Property-based (hypothesis), with a small budget per ``make test``: each test draws
MAX_EXAMPLES inputs.  The inputs mix the spec's real field names with hostile values
(huge and non-finite numbers, booleans, deep or aliased YAML, odd text), so that most
reach the validators rather than stop at the first unknown key.
"""
from __future__ import annotations

import time
import tracemalloc

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_cli import TINY, invoke

from organoid_cli.campaign.expressions import Expression, ExpressionError
from organoid_cli.model.spec import RunSpec, SpecError, spec_from_dict

MAX_EXAMPLES = 40
#: Time and memory bounds of one input (validation only: nothing is simulated).
TIME_S = 3.0
MEMORY_B = 64 * 2**20

FUZZ = settings(max_examples=MAX_EXAMPLES, deadline=None, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])

FIELDS = sorted({f"{section}.{name}" for section, model in RunSpec.model_fields.items()
                 if hasattr(model.annotation, "model_fields")
                 for name in model.annotation.model_fields} | {"seed", "name"})

NUMBERS = st.one_of(
    st.integers(min_value=-2**70, max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, 1, -1, 1e-300, 1e300, 2**63, 2**64, 10**7, 1e12, 0.5, 1.2]),
)
SCALARS = st.one_of(st.none(), st.booleans(), NUMBERS, st.text(max_size=12))
VALUES = st.recursive(SCALARS, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                       st.dictionaries(st.text(max_size=6), inner, max_size=4)),
                      max_leaves=12)
#: YAML text of a value: plain, or hostile (deep nesting, an alias bomb, stray syntax).
YAML_TEXT = st.one_of(
    VALUES.map(lambda v: yaml.safe_dump(v, default_flow_style=True).strip()),
    st.integers(min_value=51, max_value=200).map(lambda n: "[" * n + "]" * n),
    st.just("{a: &a [1, 1, 1, 1, 1, 1, 1, 1, 1, 1], b: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a, *a], "
            "c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b, *b], d: &d [*c, *c, *c, *c, *c, *c, *c, *c, *c, *c], "
            "e: [*d, *d, *d, *d, *d, *d, *d, *d, *d, *d]}"),
    st.text(alphabet="[]{}&*:!,-'\" ab1.", max_size=30),
)


def _bounded(fn, *args):
    """Call ``fn(*args)``; assert the time and memory bounds; return what it returned."""
    tracemalloc.start()
    t0 = time.perf_counter()
    try:
        return fn(*args)
    finally:
        elapsed = time.perf_counter() - t0
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        assert elapsed < TIME_S, f"{elapsed:.1f} s"
        assert peak < MEMORY_B, f"{peak / 2**20:.0f} MB"


def _validates_or_refuses(data, overrides=()):
    """A spec dict validates (a RunSpec) or is refused with a one-line SpecError."""
    try:
        return spec_from_dict(data, list(overrides))
    except SpecError as err:
        assert "\n" not in str(err) and str(err)
        return None


@FUZZ
@given(st.dictionaries(st.sampled_from(FIELDS), VALUES, max_size=6))
def test_fuzz_run_specs(fields):
    """Run specs: the real dotted fields with any values."""
    data: dict = {}
    for key, value in fields.items():
        section, _, leaf = key.rpartition(".")
        (data.setdefault(section, {}) if section else data)[leaf] = value
    _bounded(_validates_or_refuses, data)


@FUZZ
@given(st.lists(st.tuples(st.sampled_from(FIELDS + ["model", "protocol", "", "a..b"]), YAML_TEXT), max_size=3))
def test_fuzz_set_values(pairs):
    """``--set`` values: YAML text of any kind on the real fields (and broken keys)."""
    base = yaml.safe_load(TINY)
    _bounded(_validates_or_refuses, base, [f"{k}={v}" for k, v in pairs])


RANGES = st.fixed_dictionaries({"start": st.sampled_from([0, -1, 0.5, 1e300, -1e300]),
                                "stop": st.sampled_from([0, 1, 2, 1e18, float("inf")]),
                                "step": st.sampled_from([0, -0.5, 0.5, 1, 1e-300, True])})
AXES = st.dictionaries(st.sampled_from(["model.alpha", "model.beta", "seed", "model.n_cells", "protocol.dt",
                                        "model.alpha, model.beta", "bogus"]),
                       st.one_of(RANGES, st.lists(SCALARS, max_size=3), SCALARS), max_size=2)
EXPRESSIONS = st.recursive(
    st.one_of(st.integers(min_value=-10**30, max_value=10**30).map(str), st.sampled_from(
        ["model.alpha", "model.beta", "replica", "seed", "nope.x", "'a'", "1e308", "0", "True"])),
    lambda inner: st.one_of(
        st.tuples(inner, st.sampled_from(["+", "-", "*", "/", "//", "%", "**", "<", "==", "and", "or"]), inner)
        .map(lambda t: f"({t[0]} {t[1]} {t[2]})"),
        inner.map(lambda e: f"not {e}"), inner.map(lambda e: f"-{e}"),
        st.tuples(st.sampled_from(["abs", "min", "max", "len"]), st.lists(inner, max_size=2))
        .map(lambda t: f"{t[0]}({', '.join(t[1])})")),
    max_leaves=8)


@settings(FUZZ, max_examples=MAX_EXAMPLES // 2)  # each one is a whole CLI call
@given(axes=AXES, replicas=st.sampled_from([1, 2, 0, -1, 10**9, True, "x"]),
       constraints=st.lists(EXPRESSIONS, max_size=2),
       extra=st.dictionaries(st.sampled_from(["set", "sweep_seed", "refine", "bogus"]), VALUES, max_size=1))
def test_fuzz_sweep_specs_dry_run(tmp_path_factory, axes, replicas, constraints, extra):
    """Sweep specs through the CLI (`organoid sweep --dry-run`): exit 0, or exit 2 with
    one line; nothing written either way."""
    where = tmp_path_factory.mktemp("fuzz")
    (where / "tiny.yaml").write_text(TINY)
    doc = {"base": "tiny.yaml", "axes": axes, "replicas": replicas, "constraints": constraints, **extra}
    try:
        text = yaml.safe_dump(doc, allow_unicode=True)
    except yaml.YAMLError:
        return
    (where / "sweep.yaml").write_text(text)
    res = _bounded(invoke, "sweep", where / "sweep.yaml", "-o", where / "res", "--dry-run")
    assert not (where / "res").exists()
    if res.exit_code != 0:
        lines = res.stderr.strip().splitlines()
        assert res.exit_code == 2 and len(lines) == 1 and lines[0].startswith("organoid: error: "), res.stderr


@FUZZ
@given(EXPRESSIONS)
def test_fuzz_constraint_expressions(text):
    """Constraint expressions: a value or an ExpressionError, never another exception."""
    data = {"model": {"alpha": 1.2, "beta": 0.0}, "replica": 0, "seed": 2**62}

    def evaluate():
        try:
            return Expression(text).evaluate(data)
        except ExpressionError as err:
            assert "\n" not in str(err)

    _bounded(evaluate)

