"""Every command in a preset's header works as written, and every cost it quotes is the
cost model's (what ``organoid sweep --dry-run`` computes).

The commands are the header lines ``#   organoid ...`` (several joined by ``&&``) and the
``organoid ...`` commands in backticks.  ``--jobs N`` is the header's placeholder for the
worker count.  A sweep is dry-run (``--dry-run``: the whole plan, nothing simulated); a
single run goes through the real command with the simulation replaced by a stub (the
command, the spec and the output path are what is checked; the physics is tested
elsewhere); the commands that read a results directory (analyze, classify, plot, ...)
are parsed by the real command line and must come in an order that works: analyze
before classify, classify before a plot of labels, every plot with ``-o``.
"""
from __future__ import annotations

import re
import shlex
import types
from pathlib import Path

import numpy as np
import pytest
import typer.main
import yaml
from typer.testing import CliRunner

from organoid_cli.campaign.plan import estimate_seconds, format_duration
from organoid_cli.cli.app import app
from organoid_cli.model.spec import load_spec
from organoid_cli.plot import kinds
from organoid_cli.simulate import SimulationResult

ROOT = Path(__file__).resolve().parents[2]
PRESETS = sorted(ROOT.glob("configs/*/*.yaml"))
#: plot kinds that draw the classify labels
LABEL_KINDS = {"phase-diagram", "reduced-volume", "energy-activity", "gallery"}


def header(path: Path) -> list[str]:
    lines = path.read_text().splitlines()
    return lines[:next((i for i, line in enumerate(lines) if not line.startswith("#")), len(lines))]


def commands(path: Path) -> list[list[str]]:
    """The header's organoid commands, each as its argument list (without 'organoid')."""
    found = []
    for line in header(path):
        texts = re.findall(r"`(organoid [^`]+)`", line)
        m = re.match(r"#\s{2,}(organoid .*?)(\s{2,}\(.*\))?$", line)
        if m:
            texts += [part.strip() for part in m.group(1).split("&&")]
        found += [shlex.split(t.replace("--jobs N", "--jobs 2"))[1:] for t in texts]
    return found


def quoted_cost(path: Path) -> str:
    (line,) = [line for line in header(path) if line.startswith("# Cost")]
    assert all("core-hour" not in other for other in header(path) if other != line), \
        f"{path.name}: a cost outside its '# Cost' line"
    return line


def invoke(args):
    return CliRunner().invoke(app, [str(a) for a in args])


def _stub_result(spec) -> SimulationResult:
    cube = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    rings = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]]
    return SimulationResult(status="finished", message="", apical=cube, basal=1.5 * cube,
                            cell_ptr=np.arange(0, 25, 4, dtype=np.int64),
                            cell_verts=np.array(sum(rings, []), np.int64),
                            trace={"t": np.array([0.0, 1.0]), "energy": np.array([2.0, 1.0])},
                            steps=10, wall_s=0.1, rules={})


def redirect(args: list[str], tmp: Path) -> list[str]:
    """The command with its results/ paths moved under tmp (nothing written in the repo)."""
    return [str(tmp / a) if a.startswith("results") else a for a in args]


@pytest.mark.parametrize("path", [p for p in PRESETS if commands(p)], ids=lambda p: p.stem)
def test_header_commands_work_as_written(path, tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    monkeypatch.setattr("organoid_cli.simulate.simulate", lambda spec, progress=None, snapshot_sink=None: _stub_result(spec),
                        raising=False)
    group = typer.main.get_command(app)
    done: list[str] = []
    for args in commands(path):
        name, rest = args[0], redirect(args[1:], tmp_path)
        if name == "sweep":
            res = invoke(["sweep", *rest, "--dry-run"])
            assert res.exit_code == 0, (args, res.stderr)
            assert "estimated cost" in res.stdout
        elif name == "run":
            res = invoke(["run", *rest, "--quiet"])
            assert res.exit_code == 0, (args, res.stderr)
            out = Path(rest[rest.index("-o") + 1])
            assert out.is_file() and load_spec(args[1]).name == path.stem
        else:  # commands on a results directory: parsed, checked for order and output
            group.commands[name].make_context(name, list(rest))
            if name == "classify":
                assert "analyze" in done, f"{path.name}: classify before analyze"
            if name == "plot":
                assert args[1] in kinds() and "-o" in args, f"{path.name}: {' '.join(args)}"
                if args[1] in LABEL_KINDS:
                    assert "classify" in done, f"{path.name}: plot {args[1]} before classify"
        done.append(name)


@pytest.mark.parametrize("path", PRESETS, ids=lambda p: p.stem)
def test_quoted_cost_is_the_cost_models(path, tmp_path, monkeypatch):
    line = quoted_cost(path)
    data = yaml.safe_load(path.read_text())
    if "base" in data or "axes" in data:
        res = invoke(["sweep", path, "-o", tmp_path / "r", "--dry-run"])
        assert res.exit_code == 0, res.stderr
        computed = re.search(r"estimated cost: (\S+) core-hours", res.stdout).group(1)
        runs = re.search(r"(\d+) runs of (\d+) in the sweep", res.stdout).group(1)
        assert f": {computed} core-hours for {runs} runs" in line, (line, computed, runs)
    else:
        s = estimate_seconds(load_spec(path))
        assert f": {format_duration(s)} ({s / 3600:.3g} core-hours)." in line, line
