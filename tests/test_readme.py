"""The README's and the tutorial's (docs/getting_started.md) literal commands work as written (the long ones shortened with --set or
--dry-run), its examples are valid specs, its costs are the presets', and it stays a
user's guide: at most 250 lines, no dates, issue numbers, commit hashes or machine names."""
from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from organoid_cli.campaign.sweepspec import SweepSpec, expand_sweep
from organoid_cli.model.spec import spec_from_dict

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()
TUTORIAL = (ROOT / "docs" / "getting_started.md").read_text()
#: commands the test shortens: a prefix of the command -> what is added to it
SHORTER = {
    "organoid run configs/examples/demo.yaml": ["--set", "protocol.t_max=2", "--set", "output.snapshot_dt=null"],
    "organoid sweep configs/examples/smoke.yaml": ["--set", "protocol.t_max=2"],
}
#: commands that need what the test does not do (an install, a second machine's catalog)
NOT_RUN = ("pip install", "make ")


def blocks(lang: str, text: str = README) -> list[str]:
    return re.findall(rf"^```{lang}\n(.*?)^```", text, re.S | re.M)


def console_commands(text: str = README) -> list[str]:
    out = []
    for block in blocks("console", text):
        for line in block.splitlines():
            line = re.sub(r"\s{2,}#.*$", "", line).strip()
            if line and not line.startswith(NOT_RUN):
                out.append(line)
    return out


def test_readme_is_short_and_says_what_is_true_now():
    assert len(README.splitlines()) <= 250
    assert not re.search(r"\b20\d\d-\d\d-\d\d\b", README), "a date"
    assert not re.search(r"\bissue \d+|#\d{2,}\b", README, re.I), "an issue number"
    assert not re.search(r"\b[0-9a-f]{7,40}\b", README.replace("17535", "")), "a commit hash"
    assert not re.search(r"EPYC|Sapphire|Zen \d|sitting|this machine", README), "a machine"


def test_readme_yaml_examples_are_valid():
    run, sweep = (yaml.safe_load(b) for b in blocks("yaml"))
    assert spec_from_dict(run).model.alpha == 0.7
    runs = expand_sweep(SweepSpec.model_validate(sweep), ROOT / "configs" / "examples")
    assert runs and all(r.spec.model.alpha + r.spec.model.beta <= 1.4 for r in runs)


def test_readme_costs_are_the_presets():
    rows = re.findall(r"^\| [^|]+ \| `(configs/paper/\w+\.yaml)`[^|]*\| `([^`]+)` \| ([\d.]+) core-hours \|$",
                      README, re.M)
    assert len(rows) >= 10
    for preset, command, cost in rows:
        assert preset in command
        line = next(line for line in (ROOT / preset).read_text().splitlines() if line.startswith("# Cost"))
        assert re.search(rf"[(:] ?{re.escape(cost)} core-hours", line), (preset, cost, line)


def test_every_readme_command_is_a_tutorial_command_in_the_same_order():
    """The README's commands are a subsequence of the tutorial's, so the run below, of the
    tutorial as written, runs each README command as written and after what it needs."""
    readme, tutorial = console_commands(README), console_commands(TUTORIAL)
    steps = iter(tutorial)
    missing = [c for c in readme if not any(c == t for t in steps)]
    assert not missing, f"README commands not in the tutorial (in this order): {missing}"


@pytest.mark.slow
def test_tutorial_commands_run_as_written(tmp_path):
    """From a fresh directory with the repository's configs/: the first run, the h5py
    one-liner, analyze, plot, export, the smoke sweep, status, analyze, classify, catalog,
    plot, report (the README's commands among them)."""
    (tmp_path / "configs").symlink_to(ROOT / "configs")
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    commands = console_commands(TUTORIAL)
    assert commands[0].startswith("organoid run") and any(c.startswith("organoid report") for c in commands)
    for command in commands:
        args = shlex.split(command)
        for prefix, extra in SHORTER.items():
            if command.startswith(prefix):
                args += extra
        if args[0] == "organoid":
            args = [sys.executable, "-m", "organoid_cli.cli", *args[1:]]
        elif args[0] == "python":
            args = [sys.executable, *args[1:]]
        proc = subprocess.run(args, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=900)
        assert proc.returncode == 0, (command, proc.stdout[-2000:], proc.stderr[-2000:])
    assert (tmp_path / "results" / "demo.h5").is_file()
    assert (tmp_path / "results" / "smoke" / "phase_diagram.png").stat().st_size > 1000
    assert (tmp_path / "results" / "smoke" / "report" / "index.html").is_file()


def test_readme_table_sweeps_dry_run(tmp_path):
    from typer.testing import CliRunner

    from organoid_cli.cli.app import app

    for command in re.findall(r"`(organoid sweep configs/paper/[^`]+)`", README):
        args = shlex.split(command)[1:]
        args[args.index("-o") + 1] = str(tmp_path / "r")
        res = CliRunner().invoke(app, [*args, "--dry-run"], catch_exceptions=False)
        assert res.exit_code == 0, (command, res.stderr)
