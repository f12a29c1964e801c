"""The command line's conventions: flags print as flags, choices are listed, -h, -o on every
command that writes, --quiet on every command that prints progress, --set on sweep, and
errors that lead to the fix (the wrong kind of spec, the nearest field, YAML line and column)."""
from __future__ import annotations

import re
import textwrap

import click
import pytest
import typer.main
from typer.testing import CliRunner

from organoid_cli.cli.app import app
from organoid_cli.plot import kinds

RUN = textwrap.dedent("""\
    name: tiny
    model: {n_cells: 32, lumen_rescaling: true, v_lumen: null}
    protocol: {t_pre: 0.1, t_max: 0.2, dt: 1.0e-4}
    output: {trace_dt: 0.05}
""")


def invoke(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


def one_error_line(res) -> str:
    assert res.exit_code == 2, (res.exit_code, res.stdout, res.stderr)
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("organoid: error: "), res.stderr
    return lines[0]


COMMANDS = sorted(typer.main.get_command(app).commands)


@pytest.mark.parametrize("command", COMMANDS)
def test_help_shows_flags_as_flags_and_lists_choices(command):
    res = invoke(command, "-h")
    assert res.exit_code == 0, res.stderr
    assert res.stdout == invoke(command, "--help").stdout
    assert "<bool>" not in res.stdout and "<str>" not in res.stdout.split("Options:")[1]
    cmd = typer.main.get_command(app).commands[command]
    for param in cmd.params:
        if isinstance(param, click.Option) and param.is_flag and not param.hidden:
            line = next(line for line in res.stdout.splitlines() if param.opts[0] in line)
            assert re.search(rf"{re.escape(param.opts[0])}\s{{2,}}\S", line) or line.rstrip().endswith(param.opts[0])
        if isinstance(param, click.Option) and isinstance(param.type, click.Choice):
            assert "<" + "|".join(param.type.choices) + ">" in res.stdout


def test_choices():
    assert "<loky|dask>" in invoke("sweep", "-h").stdout
    bench = invoke("bench", "-h").stdout
    assert "<euler|lumen_implicit>" in bench and "<vertex_mean|perimeter>" in bench


def test_plot_help_lists_every_kind_with_one_line():
    out = invoke("plot", "-h").stdout
    section = out.split("Kinds:")[1]
    for name, fn in kinds().items():
        first = fn.__doc__.strip().splitlines()[0]
        assert re.search(rf"^  {re.escape(name)}\s+{re.escape(first.split()[0])}", section, re.M), name


def test_metavars_are_consistent():
    for command in COMMANDS:
        out = invoke(command, "-h").stdout
        usage = out.splitlines()[0]
        assert not re.search(r"\{[a-z]", usage), usage      # no lower-case {spec}
        assert "results/NAME" not in out


@pytest.mark.parametrize("command", ["run", "sweep", "analyze", "classify", "catalog build", "status", "report"])
def test_quiet_where_progress_is_printed(command):
    assert "-q, --quiet" in invoke(*command.split(), "-h").stdout


@pytest.mark.parametrize("command", ["run", "sweep", "plot", "export", "report"])
def test_dash_o_where_an_output_is_written(command):
    assert "-o, --output" in invoke(command, "-h").stdout


def test_completion_is_on():
    assert "--install-completion" in invoke("--help").stdout


def test_export_vtk_is_a_hidden_alias_of_o(tmp_path, monkeypatch):
    calls = []
    monkeypatch.setattr("organoid_cli.export.export_vtk",
                        lambda run, out, snapshot=None, triangulate=False: calls.append(out) or out)
    assert "--vtk" not in invoke("export", "-h").stdout
    run = tmp_path / "r.h5"
    assert invoke("export", run, "-o", tmp_path / "a.vtu").exit_code == 0
    assert invoke("export", run, "--vtk", tmp_path / "b.vtu").exit_code == 0
    assert calls == [tmp_path / "a.vtu", tmp_path / "b.vtu"]
    assert "export needs -o OUT.vtu" in one_error_line(invoke("export", run))


def test_run_spec_given_to_sweep_and_sweep_spec_given_to_run(tmp_path):
    run = tmp_path / "run.yaml"
    run.write_text(RUN)
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text("name: s\nbase: run.yaml\naxes: {model.alpha: [0.5, 0.9]}\n")
    line = one_error_line(invoke("sweep", run, "-o", tmp_path / "res"))
    assert "is a run spec" in line and f"organoid run {run} -o OUT.h5" in line
    line = one_error_line(invoke("run", sweep, "-o", tmp_path / "r.h5"))
    assert "is a sweep spec" in line and f"organoid sweep {sweep} -o" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.yaml", "sweep.yaml"]


def test_unknown_set_key_suggests_the_nearest_field(tmp_path):
    run = tmp_path / "run.yaml"
    run.write_text(RUN)
    line = one_error_line(invoke("run", run, "-o", tmp_path / "r.h5", "--set", "model.alpah=1"))
    assert line.endswith("model.alpah: unknown key (did you mean model.alpha?)")
    line = one_error_line(invoke("run", run, "-o", tmp_path / "r.h5", "--set", "protocl.dt=1e-4"))
    assert "(did you mean protocol?)" in line
    line = one_error_line(invoke("run", run, "-o", tmp_path / "r.h5", "--set", "model.zzzzz=1"))
    assert line.endswith("model.zzzzz: unknown key")


def test_yaml_syntax_error_gives_line_and_column(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("model:\n  alpha: 1.0\n   beta: 2\n")
    line = one_error_line(invoke("run", bad, "-o", tmp_path / "r.h5"))
    assert "unreadable YAML at line 3, column 8" in line


def test_sweep_set_changes_the_runs_and_their_ids(tmp_path):
    (tmp_path / "run.yaml").write_text(RUN)
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text("name: s\nbase: run.yaml\naxes: {model.alpha: [0.5, 0.9]}\n")
    from organoid_cli.campaign.sweepspec import expand_sweep, load_sweep

    plain, where = load_sweep(sweep)
    changed, _ = load_sweep(sweep, ["model.beta=0.4", "protocol.t_max=0.3"])
    a, b = expand_sweep(plain, where), expand_sweep(changed, where)
    assert [r.spec.model.beta for r in b] == [0.4, 0.4] and [r.spec.protocol.t_max for r in b] == [0.3, 0.3]
    assert {r.run_id for r in a}.isdisjoint({r.run_id for r in b})
    c = expand_sweep(load_sweep(sweep, ["model.beta=0.4"])[0], where)
    res = invoke("sweep", sweep, "-o", tmp_path / "res", "--dry-run", "--set", "model.beta=0.4")
    assert res.exit_code == 0, res.stderr
    assert all(r.run_id in res.stdout for r in c) and not any(r.run_id in res.stdout for r in a)
    line = one_error_line(invoke("sweep", sweep, "-o", tmp_path / "res", "--set", "model.alpha=1"))
    assert "--set model.alpha: is an axis of this sweep" in line
    line = one_error_line(invoke("sweep", sweep, "-o", tmp_path / "res", "--set", "model.betta=1", "--dry-run"))
    assert "(did you mean model.beta?)" in line


def test_status_quiet_is_one_line(tmp_path):
    (tmp_path / "run.yaml").write_text(RUN)
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text("name: s\nbase: run.yaml\naxes: {model.alpha: [0.5, 0.9]}\n")
    res_dir = tmp_path / "res"
    (res_dir / "runs").mkdir(parents=True)
    from organoid_cli.campaign.plan import write_manifest
    from organoid_cli.campaign.sweep import plan_sweep
    from organoid_cli.campaign.sweepspec import load_sweep

    spec, where = load_sweep(sweep)
    write_manifest(plan_sweep(spec, where, res_dir))
    res = invoke("status", res_dir, "-q")
    assert res.exit_code == 0, res.stderr
    assert res.stdout.strip().splitlines() == [f"{res_dir}: 2 runs (sweep 's', 2 in its expansion): 2 pending"]
