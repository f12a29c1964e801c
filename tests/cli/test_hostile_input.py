"""Hostile input (issue 16): no input makes ``organoid`` hang, grow without bound or print a
traceback; every refusal is one ``organoid: error:`` line, exit 2, nothing written.

One test (or one parametrized case) per item of the issue; the item number is in each
docstring.  The sweep claims (item 16) are tests/campaign/test_claims.py, the fuzz test (item 17)
tests/cli/test_fuzz.py.
"""
from __future__ import annotations

import shutil
import textwrap
import time

import pytest
import yaml
from test_cli import TINY, _assert_bad_input, invoke, outdir, tiny  # noqa: F401 (fixtures)

from organoid_cli.campaign.catalog import build_results_catalog
from organoid_cli.campaign.expressions import Expression, ExpressionError
from organoid_cli.campaign.progress import status_report
from organoid_cli.model.spec import SpecError, load_spec, run_id, spec_from_dict
from organoid_cli.store import read_summary, write_failure
from organoid_cli.campaign.sweepspec import SweepSpec, load_sweep

#: Wall-time bound of one refusal: each used to hang, spin or grow for minutes.
FAST_S = 5.0


def _refused_fast(outdir, *args, needles=()):
    """Run the CLI; assert the one-line exit-2 refusal, within FAST_S, nothing written."""
    t0 = time.perf_counter()
    res = invoke(*args)
    assert time.perf_counter() - t0 < FAST_S, args
    _assert_bad_input(res, outdir, *needles)
    return res


def _sweep_file(tmp_path, body: str):
    """A sweep spec over the tiny run spec of test_cli, with ``body`` appended."""
    (tmp_path / "tiny.yaml").write_text(TINY)
    path = tmp_path / "sweep.yaml"
    path.write_text("name: hostile\nbase: tiny.yaml\n" + textwrap.dedent(body))
    return path


def _tiny_spec(*overrides: str):
    """The tiny run spec of test_cli with ``--set`` overrides."""
    return spec_from_dict(yaml.safe_load(TINY), list(overrides))


LAUGHS = textwrap.dedent("""\
    a: &a ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]
    b: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a, *a]
    c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b, *b]
    d: &d [*c, *c, *c, *c, *c, *c, *c, *c, *c, *c]
    e: &e [*d, *d, *d, *d, *d, *d, *d, *d, *d, *d]
    f: &f [*e, *e, *e, *e, *e, *e, *e, *e, *e, *e]
    g: &g [*f, *f, *f, *f, *f, *f, *f, *f, *f, *f]
    h: &h [*g, *g, *g, *g, *g, *g, *g, *g, *g, *g]
    i: &i [*h, *h, *h, *h, *h, *h, *h, *h, *h, *h]
""")
DEEP = "[" * 3000 + "]" * 3000


# ------------------------------------------------------------------ 1, 5, 9, 10, 12, 15: run specs


@pytest.mark.parametrize("overrides, needle", [
    (["activity.profile=constant", "activity.k_t1=.inf"], "activity.k_t1"),            # 1
    (["activity.profile=constant", "activity.k_t1=1e12"], "per junction and time step"),  # 1
    (["model.n_cells=10000000"], "limits.max_cells"),                                   # 5
    (["protocol.t_max=1e300"], "limits.max_steps"),                                     # 5
    (["initial.thomson_starts=100000"], "limits.max_thomson_starts"),                    # 1
    (["protocol.dt=1e-300"], "limits.max_steps"),                                       # 9
    (["protocol.unstable_retries=5"], "protocol.unstable_retries"),                     # 5
    (["protocol.t_max=20000", "protocol.unstable_retries=4"], "halved by protocol.unstable_retries"),  # 5
    (["protocol.t_pre=0", "protocol.t_max=0", "protocol.dt=1e-300"], "output.trace_dt"),  # 9
    (["seed=18446744073709551616"], "seed"),                                            # 10
    (["initial.shell_seed=18446744073709551616"], "initial.shell_seed"),                # 10
    (["model.alpha=.inf"], "model.alpha"),                                              # 12
    (["model.k_cell=.inf"], "model.k_cell"),                                            # 12
    (["model.alpha=true"], "model.alpha"),                                              # 15
    (["seed=true"], "seed"),                                                            # 15
])
def test_absurd_run_spec_refused(tiny, outdir, overrides, needle):
    """Items 1, 5, 9, 10, 12, 15: an infinite or huge active rate, 10^7 cells, t_max = 1e300,
    dt = 1e-300, a seed >= 2^64, inf/nan and booleans for numbers are refused up front,
    naming the field (they hung, ran silently, or failed late with a traceback)."""
    args = [a for o in overrides for a in ("--set", o)]
    _refused_fast(outdir, "run", tiny, "-o", outdir / "r.h5", *args, needles=(needle,))


def test_limits_override_and_stay_out_of_the_run_id(tiny):
    """Items 1, 5: a limit is raised in the spec (or by --set) where a real user needs more,
    and it is no part of the run's identity."""
    with pytest.raises(SpecError, match="limits.max_cells"):
        load_spec(tiny, ["model.n_cells=6000"])
    big = load_spec(tiny, ["model.n_cells=6000", "limits.max_cells=10000"])
    assert big.model.n_cells == 6000
    plain = load_spec(tiny)
    assert run_id(load_spec(tiny, ["limits.max_steps=100000000000"])) == run_id(plain)
    assert "limits" not in plain.resolved()


def test_bench_rate_and_cells_refused(outdir):
    """Item 1: `bench --k-t1 inf` hung inside the compiled loop; huge rates and cell numbers
    are refused before anything is built."""
    for args, needle in ((["--k-t1", "inf"], "--k-t1"), (["--k-t1", "1e12", "--nc", "100"], "per junction"),
                         (["--nc", "10000000"], "--nc")):
        res = invoke("bench", *args)
        assert res.exit_code == 2 and len(res.stderr.strip().splitlines()) == 1 and needle in res.stderr


def test_integrator_refuses_unbounded_rate():
    """Item 1: the compiled loop's next-event sampling never gets a rate it cannot draw
    in bounded time, whoever builds the integrator."""
    from organoid_cli.bench import bench_integrator

    with pytest.raises(ValueError, match="finite"):
        bench_integrator(32, k_t1=float("inf"))
    with pytest.raises(ValueError, match="per junction"):
        bench_integrator(32, k_t1=1e9)


def test_compiled_loop_returns_often(monkeypatch):
    """Item 1: the loop returns to Python (progress, Ctrl-C) every few thousand steps even
    when the trace rows are far apart, and the chunking does not change the result."""
    from organoid_cli import simulate as sim

    spec = spec_from_dict({"model": {"n_cells": 32, "lumen_rescaling": True, "v_lumen": None},
                           "protocol": {"t_pre": 0.0, "t_max": 0.4, "dt": 1e-4, "stop_when_converged": False},
                           "output": {"trace_dt": 0.4}})
    whole = sim.simulate(spec)
    monkeypatch.setattr(sim, "CHUNK_STEPS_MAX", 250)
    calls = []
    chunked = sim.simulate(spec, progress=lambda done, total: calls.append(done))
    assert len(calls) >= 4000 // 250
    assert (chunked.apical == whole.apical).all() and chunked.steps == whole.steps == 4000
    assert sim.chunk_steps(10**6) >= sim.CHUNK_STEPS_MIN and sim.chunk_steps(300) <= sim.CHUNK_STEPS_MAX


def test_interrupt_between_trace_rows(monkeypatch):
    """Item 1: Ctrl-C (a KeyboardInterrupt raised at the first return to Python) stops a
    run long before its first trace row."""
    from organoid_cli import simulate as sim

    monkeypatch.setattr(sim, "CHUNK_STEPS_MAX", 200)
    spec = spec_from_dict({"model": {"n_cells": 32, "lumen_rescaling": True, "v_lumen": None},
                           "protocol": {"t_pre": 0.0, "t_max": 1000.0, "dt": 1e-4},
                           "output": {"trace_dt": 1000.0}})

    def interrupt(done, total):
        raise KeyboardInterrupt

    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        sim.simulate(spec, progress=interrupt)
    assert time.perf_counter() - t0 < FAST_S


# ------------------------------------------------------------------ 3, 6: the one YAML reader


@pytest.mark.parametrize("where", ["run spec", "sweep spec", "--set", "--thresholds"])
@pytest.mark.parametrize("kind", ["deep", "laughs"])
def test_yaml_bombs_refused_everywhere(tmp_path, tiny, outdir, where, kind):
    """Items 3, 6: nesting 3000 deep (a RecursionError) and a billion laughs (memory without
    bound in a sweep's set:) are refused in one line by every path that reads YAML."""
    bomb = f"x: {DEEP}\n" if kind == "deep" else LAUGHS
    needle = "nested more than" if kind == "deep" else "aliases are expanded"
    bomb_file = tmp_path / "bomb.yaml"
    if where == "run spec":
        bomb_file.write_text(TINY + bomb)
        args = ["run", bomb_file, "-o", outdir / "r.h5"]
    elif where == "sweep spec":
        args = ["sweep", _sweep_file(tmp_path, "set:\n" + textwrap.indent(bomb, "  ")), "-o", outdir / "res"]
    elif where == "--set":
        value = DEEP if kind == "deep" else "{" + ", ".join(LAUGHS.splitlines()) + "}"
        args = ["run", tiny, "-o", outdir / "r.h5", "--set", f"model.alpha={value}"]
    else:
        bomb_file.write_text(bomb)
        args = ["classify", outdir, "--thresholds", bomb_file]
    _refused_fast(outdir, *args, needles=(needle,))


def test_recursive_alias_refused(tmp_path):
    """Item 3: an alias inside the node it names (a recursive document) is refused."""
    from organoid_cli.model.yamlio import YamlError, load_yaml

    with pytest.raises(YamlError, match="contains it"):
        load_yaml("a: &x [1, *x]\n")
    assert load_yaml("base: &b {alpha: 1}\nother: *b\n") == {"base": {"alpha": 1}, "other": {"alpha": 1}}


# ------------------------------------------------------------------ 2, 4, 8, 15: sweeps


@pytest.mark.parametrize("body, needle", [
    ("axes:\n  model.alpha: {start: 0, stop: 1.0e18, step: 1}\n", "limits.max_runs"),                 # 2
    ("replicas: 1000000000\n", "limits.max_runs"),                                                   # 2
    ("axes:\n  model.alpha: {start: 0, stop: 1.0e6, step: 1}\n  model.beta: {start: 0, stop: 1.0e6, step: 1}\n",
     "limits.max_runs"),                                                                             # 2
    ("constraints: ['9**9**9**9 > 1']\n", "too large"),                                              # 4
    ("constraints: ['1 / (model.alpha - model.alpha) > 0']\n", "division by zero"),                  # 8
    ("axes:\n  model.alpha: {start: 0, stop: 1, step: 0}\n", "axes.model.alpha.step"),               # 15
    ("axes:\n  model.alpha: [true, false]\n", "expected a number"),                                  # 15
    ("axes:\n  seed: [18446744073709551616]\n", "seed"),                                             # 10
])
def test_absurd_sweep_refused_under_dry_run(tmp_path, outdir, body, needle):
    """Items 2, 4, 8, 10, 15: 1e18 points, 10^9 replicas, a 10^12-point grid are counted
    before anything is expanded; unbounded powers and a division by zero in a constraint,
    a range step of 0 (it got a message about lists), booleans and seeds >= 2^64 on an
    axis are one line, even under --dry-run."""
    _refused_fast(outdir, "sweep", _sweep_file(tmp_path, body), "-o", outdir / "res", "--dry-run",
                  needles=(needle,))


def test_sweep_limit_override(tmp_path):
    """Item 2: limits.max_runs of the sweep file raises the bound."""
    path = _sweep_file(tmp_path, "replicas: 60000\nlimits: {max_runs: 100000}\n")
    spec, _ = load_sweep(path)
    assert spec.replicas == 60000


def test_empty_shard_refused(tmp_path, outdir):
    """Item 15: `--shard ''` meant "no shard"; it is a malformed I/N now."""
    _refused_fast(outdir, "sweep", _sweep_file(tmp_path, ""), "-o", outdir / "res", "--shard", "",
                  needles=("--shard",))


@pytest.mark.parametrize("text, needle", [
    ("9**9**9**9 > 1", "too large"), ("2**-10**9 > 0", "too large"), ("1/0 > 0", "division by zero"),
    ("10.0**400 > 1", "overflow"), ("'ab' * 10**9 == 'x'", "only numbers"), ("min() > 1", "cannot evaluate"),
    ("(-8)**0.5 > 1", "not a real number"), ("model.alpha < 'x'", "cannot evaluate"),
    ("1" + "+1" * 600 + " > 0", "longer than"),
])
def test_bounded_expressions(text, needle):
    """Items 4, 8: every arithmetic failure or excess of a constraint is an ExpressionError,
    fast."""
    t0 = time.perf_counter()
    with pytest.raises(ExpressionError, match=needle):
        Expression(text).evaluate({"model": {"alpha": 1.2}})
    assert time.perf_counter() - t0 < 1.0
    assert Expression("2**10 == 1024 and abs(-model.alpha) < 2").evaluate({"model": {"alpha": 1.2}})


# ------------------------------------------------------------------ 7: scheduler


def test_unreachable_scheduler_refused_before_writing(tmp_path, outdir):
    """Item 7: a bad or unreachable --scheduler was a traceback (exit 1) after the results
    directory was written; it is checked first now.  The dask client is imported first,
    so that the bound times the refusal, not a one-off import (12 s once under load)."""
    import socket

    import distributed  # noqa: F401  (the import the --backend dask path makes)

    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    sweep = _sweep_file(tmp_path, "")
    for address, needle in ((f"tcp://127.0.0.1:{port}", "cannot reach"), ("nonsense", "HOST:PORT")):
        _refused_fast(outdir, "sweep", sweep, "-o", outdir / "res", "--backend", "dask", "--scheduler", address,
                      needles=("--scheduler", needle))


# ------------------------------------------------------------------ 10: a failing run in a sweep


def test_execute_run_never_raises(tmp_path):
    """Item 10: a run whose failure record cannot be written either (a seed beyond int64
    slipped past validation) is still a summary, not an exception that aborts the sweep;
    and a failure message is one bounded line (a Numba error was several kB)."""
    from organoid_cli.campaign.execute import MAX_MESSAGE, execute_run

    spec = _tiny_spec()
    object.__setattr__(spec, "seed", 2**64)  # bypasses validation, as a stale pickle could
    summary = execute_run(spec, str(tmp_path / "x.h5"))
    assert summary["status"] == "error" and not summary["recorded"]
    assert len(summary["message"]) <= 2 * MAX_MESSAGE + 100 and "\n" not in summary["message"]


# ------------------------------------------------------------------ 11: --set of a section


def test_set_section_merges(tiny):
    """Item 11: `--set 'model={alpha: 0.9}'` replaced the whole section (n_cells, lumen
    rescaling back to defaults); it merges into it now."""
    spec = load_spec(tiny, ["model={alpha: 0.9}"])
    assert spec.model.alpha == 0.9 and spec.model.n_cells == 32 and spec.model.lumen_rescaling


# ------------------------------------------------------------------ 13: one notion of "this file is run X"


def test_foreign_run_file_counted_once(tmp_path):
    """Item 13: run A's file under B's name was listed twice (as A) by catalog and status;
    it is B, foreign (issue 38: kept aside when B is run, not overwritten), for the sweep,
    the catalog and status alike."""
    from organoid_cli.campaign.results_dir import RUNS_DIR, run_path, run_state

    out = tmp_path / "res"
    (out / RUNS_DIR).mkdir(parents=True)
    spec_a, spec_b = _tiny_spec(), _tiny_spec("model.alpha=0.9")
    a, b = run_id(spec_a), run_id(spec_b)
    write_failure(run_path(out, a), spec_a, "boom")
    shutil.copyfile(run_path(out, a), run_path(out, b))
    assert read_summary(run_path(out, b))["run_id"] == a
    df = build_results_catalog(out)
    assert sorted(df["run_id"]) == sorted([a, b])
    row = df.set_index("run_id").loc[b]
    assert row["status"] == "foreign" and "foreign" in row["message"]
    assert run_state(run_path(out, b), b)[0] == "foreign"
    report = status_report(out)
    counts = dict(line.split() for line in report.splitlines()[1:3])
    assert report.startswith(f"{out}: 2 runs") and counts == {"error": "1", "foreign": "1"}, report


# ------------------------------------------------------------------ 14: usage errors


@pytest.mark.parametrize("args, needle", [
    (["sweep", "x.yaml", "-o", "res", "--jobs", "0"], "--jobs"),
    (["sweep", "x.yaml"], "Missing option"),
    (["frobnicate"], "No such command"),
    (["run", "x.yaml", "-o", "r.h5", "--frobnicate"], "No such option"),
])
def test_usage_errors_one_line(args, needle):
    """Item 14: Typer's multi-line box is the one `organoid: error:` line (exit 2)."""
    res = invoke(*args)
    assert res.exit_code == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("organoid: error: ") and needle in lines[0], res.stderr


def test_usage_error_of_the_installed_command():
    """Item 14: the console entry point itself (not only the test runner) gives the line."""
    import subprocess
    import sys

    res = subprocess.run([sys.executable, "-c", "from organoid_cli.cli.app import app; app()", "sweep", "x.yaml",
                          "-o", "r", "--jobs", "0"], capture_output=True, text=True, timeout=60)
    assert res.returncode == 2 and res.stderr.strip().splitlines() == [res.stderr.strip()]
    assert res.stderr.startswith("organoid: error: Invalid value for '--jobs'")


def test_range_step_zero_message():
    """Item 15: the error of a {start, stop, step} axis names the range's field."""
    with pytest.raises(Exception) as err:
        SweepSpec.model_validate({"axes": {"model.alpha": {"start": 0, "stop": 1, "step": 0}}})
    assert "step" in str(err.value) and "list" not in str(err.value)
