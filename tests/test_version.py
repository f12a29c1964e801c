"""The version: one source of truth, and the commit of a development install."""
from __future__ import annotations

import re
import shutil
import subprocess
import tomllib
from pathlib import Path

import pytest

import organoid_cli
from organoid_cli import _version

ROOT = Path(__file__).resolve().parent.parent


def test_pyproject_reads_the_version_module():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "version" in project["project"]["dynamic"] and "version" not in project["project"]
    attr = project["tool"]["setuptools"]["dynamic"]["version"]["attr"]
    assert attr == "organoid_cli._version.__version__"
    assert re.fullmatch(r"\d+\.\d+\.\d+", organoid_cli.__version__)


@pytest.mark.skipif(shutil.which("git") is None or not (ROOT / ".git").exists(),
                    reason="not a git checkout")
def test_development_install_names_its_commit():
    head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True,
                          text=True, check=True).stdout.strip()
    dirty = subprocess.run(["git", "-C", str(ROOT), "diff", "--quiet", "HEAD", "--"]).returncode != 0
    _version.commit.cache_clear()  # computed once per process: HEAD may have moved since
    full = _version.full_version()
    m = re.fullmatch(r"(\d+\.\d+\.\d+)\+g([0-9a-f]{12})(\.dirty)?", full)
    assert m, full
    assert m.group(1) == organoid_cli.__version__
    assert head.startswith(m.group(2))
    assert bool(m.group(3)) == dirty


def test_outside_a_checkout_the_release_number_alone(tmp_path, monkeypatch):
    fake = tmp_path / "site" / "organoid_cli" / "_version.py"
    fake.parent.mkdir(parents=True)
    fake.write_text("")
    monkeypatch.setattr(_version, "__file__", str(fake))
    _version.commit.cache_clear()
    try:
        assert _version.commit() == ""
        assert _version.full_version() == organoid_cli.__version__
    finally:
        _version.commit.cache_clear()


def test_citation_and_changelog_name_this_release():
    import yaml

    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text(encoding="utf-8"))
    assert str(cff["version"]) == organoid_cli.__version__
    assert cff["license"] == "MIT" and "MIT License" in (ROOT / "LICENSE").read_text()
    paper = cff["preferred-citation"]
    assert [a["family-names"] for a in paper["authors"]] == ["Rozman", "Krajnc", "Ziherl"]
    first = next(line for line in (ROOT / "CHANGELOG.md").read_text().splitlines()
                 if line.startswith("## "))
    assert first == f"## {organoid_cli.__version__}"
