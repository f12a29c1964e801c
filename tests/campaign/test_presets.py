"""Sweep presets in configs/: expansion only (no simulation) - run counts, grids,
constraints, overrides, protocol values, seeds; and every run spec in configs/ loads."""
from __future__ import annotations

import functools
import itertools
import re
from pathlib import Path

import pytest
import yaml

from organoid_cli.kernels.dynamics import activity_level
from organoid_cli.kernels.params import PROFILES
from organoid_cli.model.protocol import rescaled_lumen_volume
from organoid_cli.simulate import t1_rule
from organoid_cli.model.spec import load_spec
from organoid_cli.campaign.sweepspec import expand_sweep, load_sweep, replica_seed

CONFIGS = Path(__file__).resolve().parents[2] / "configs"
#: configs/ by purpose: the folder every preset lives in
FOLDERS = ("paper", "studies", "examples")


def preset(name: str) -> Path:
    """The file of preset ``name`` in its folder of configs/."""
    (path,) = CONFIGS.glob(f"*/{name}.yaml")
    return path

# preset -> number of runs it must expand to
RUN_COUNTS = {
    "smoke": 4,
    "demo_sweep": 6,
    "fig1e": sum(1 for i in range(1, 26) for j in range(1, 26) if i + j <= 26),  # alpha, beta = i/10, j/10
    "fig1f": sum(1 for i in range(1, 26) for j in range(1, 26) if i + j <= 26),
    "fig2a": 5 * 100 + 1,
    "fig2e": 5,
    "suppfig3": 5 * 4,
    "suppfig1cd": 3 * 2,  # the three hybrids x (the caption's v_lumen = 100, the rescaled lumen)
    "suppfig4a": 4 * 5,  # the Fig. 1d pairs x K_lumen
    "suppfig5": 4 * 300,
    "grid_k0_nc100": 5 * 5 - 3,  # alpha + beta <= 2.6 drops (1.2, 1.5), (1.5, 1.2), (1.5, 1.5)
    "grid_k0_nc300": 6,
    "fig1e_refined": sum(1 for i in range(13) for j in range(13) if i + j <= 12),  # 0.1 + 0.2 i, level 0
    "fig1e_fast": sum(1 for i in range(13) for j in range(13) if i + j <= 12),  # the same level 0
    "fig1f_refined": sum(1 for i in range(13) for j in range(13) if i + j <= 12),  # the same level 0, Euler
    "fig1f_fast": sum(1 for i in range(13) for j in range(13) if i + j <= 12),  # fig1e_fast's level 0, active
    "fig1e_coarse": sum(1 for i in range(7) for j in range(7) if i + j <= 6),  # 0.1 + 0.4 i, level 0
    "dt_study_nc100": 4 * 2 * 5,  # Fig. 1d points x (Euler 1e-4, lumen-implicit 5e-4) x seeds 1-5
    "dt_study_nc300": 4 * 2 * 5,
    "suppfig4b": 5 * 3,
    "suppfig4b_fast": 5 * 3,
    "t1_rules": 14 * 4,
    "fig4a": 4 * 10,
    "fig2_ou": 2 * 4,  # profiles x sigma^(0)  # the Fig. 1d pairs x 10 growing instances (the paper: 25; see its header)
}
#: the growing-organoid run specs of Fig. 4 -> (alpha, beta), activity (profile, k_T1^(0)), t_max
FIG4_RUNS = {
    "fig4b_spherical": ((1.2, 1.2), ("none", 0.0), 3000.0),
    "fig4c_budded": ((1.1, 0.5), ("none", 0.0), 3000.0),
    "fig4d_stomatocyte": ((0.5, 1.1), ("none", 0.0), 3000.0),
    "fig4e_growth_only": ((0.7, 0.5), ("none", 0.0), 3000.0),
    "fig4_branched_growth": ((0.7, 0.5), ("linear", 200.0), 3000.0),
}
FIG1D_PAIRS = [(0.7, 0.5), (1.1, 0.5), (0.5, 1.1), (1.2, 1.2)]


@functools.lru_cache(maxsize=None)
def expand(name: str):
    sweep, where = load_sweep(preset(name))
    return sweep, tuple(expand_sweep(sweep, where))


def pair(run) -> tuple[float, float]:
    return round(run.spec.model.alpha, 9), round(run.spec.model.beta, 9)


def steps(run) -> int:
    p = run.spec.protocol
    return round((p.t_pre + p.t_max) / p.dt)


def test_fig1e_grid_count_is_325():
    assert RUN_COUNTS["fig1e"] == 325  # the triangle alpha + beta <= 2.6 of the 0.1 grid on [0.1, 2.5]^2


def test_configs_split_into_run_specs_and_the_presets_tested_here():
    """Every YAML in configs/ is either a run spec or a sweep preset covered by this file."""
    sweeps, specs = set(), set()
    for path in CONFIGS.glob("*/*.yaml"):
        data = yaml.safe_load(path.read_text())
        (sweeps if "axes" in data or "base" in data else specs).add(path.stem)
    assert sweeps == set(RUN_COUNTS)
    assert {"demo", "fig1c_spherical", "fig1c_stomatocyte", "fig1c_budded", "fig1d_spherical",
            "fig1d_stomatocyte", "fig1d_budded", "fig1d_branched", *FIG4_RUNS} <= specs


@pytest.mark.parametrize("path", sorted(p for p in CONFIGS.glob("*/*.yaml")
                                        if not {"axes", "base"} & set(yaml.safe_load(p.read_text()))),
                         ids=lambda p: p.stem)
def test_every_run_spec_in_configs_still_loads(path):
    spec = load_spec(path)
    assert spec.name == path.stem


@pytest.mark.parametrize("name", sorted(RUN_COUNTS))
def test_preset_run_count_matches_and_is_stated_in_its_comments(name):
    sweep, runs = expand(name)
    assert len(runs) == RUN_COUNTS[name]
    stated = re.search(r"^# Runs: (.*)$", preset(name).read_text(), re.M)
    assert stated, f"{name}.yaml: no '# Runs: ...' line"
    text = stated.group(1)
    number = int(re.findall(r"\d+", text.rsplit("=", 1)[1])[0]) if "=" in text else int(re.match(r"\d+", text)[0])
    assert number == len(runs)
    assert "core-hours" in preset(name).read_text()


@pytest.mark.parametrize("name", sorted(RUN_COUNTS))
def test_preset_runs_are_distinct_labelled_and_on_whole_steps(name):
    sweep, runs = expand(name)
    assert sweep.name == name
    assert len({r.run_id for r in runs}) == len(runs)
    assert [r.index for r in runs] == list(range(len(runs)))
    for r in runs:
        assert r.spec.name == name  # run files say which campaign they belong to
        dt = r.spec.protocol.dt
        # the paper's explicit step everywhere, except the larger steps of the time-step
        # study, of the cheap fig1e, fig1f and Supp. Fig. 4b and of the demo
        assert (dt, r.spec.protocol.integrator) == (1e-4, "euler") or (
            name.startswith(("dt_study", "fig1e_fast", "fig1f_fast", "suppfig4b_fast", "demo_sweep")) and (dt, r.spec.protocol.integrator) == (5e-4, "lumen_implicit"))
        for value in (r.spec.protocol.t_pre, r.spec.protocol.t_max, r.spec.output.trace_dt,
                      r.spec.output.snapshot_dt or dt):
            assert abs(value / dt - round(value / dt)) < 1e-6


def test_smoke_is_a_small_2x2_grid_with_t1s():
    _, runs = expand("smoke")
    assert sorted(pair(r) for r in runs) == sorted(itertools.product([0.7, 1.2], [0.5, 1.2]))
    for r in runs:
        s = r.spec
        assert s.model.n_cells == 100 and s.model.lumen_rescaling
        assert s.model.resolved_v_lumen() == pytest.approx(8.534, abs=1e-3)
        assert (s.protocol.t_pre, s.protocol.t_max) == (1.0, 10.0) and steps(r) == 110_000
        assert (s.activity.profile, s.activity.k_t1) == ("linear", 100.0)
        assert s.output.trace_dt == 0.5 and s.output.snapshot_dt in (None, 5.0)
    assert sum(steps(r) * r.spec.model.n_cells for r in runs) <= 4 * 110_000 * 100  # stays a smoke


def test_demo_sweep_is_the_coarse_3x2_campaign():
    _, runs = expand("demo_sweep")
    assert [pair(r) for r in runs] == list(itertools.product([0.5, 0.9, 1.3], [0.5, 0.9]))  # beta fastest
    for r in runs:
        s = r.spec
        assert s.model.n_cells == 100 and s.model.lumen_rescaling
        assert (s.activity.profile, s.activity.k_t1, s.activity.rescale_with_n_cells) == ("linear", 200.0, False)
        assert (s.protocol.t_pre, s.protocol.t_max) == (5.0, 300.0)
        assert (s.protocol.integrator, s.protocol.dt) == ("lumen_implicit", 5e-4)
        assert (s.output.trace_dt, s.output.snapshot_dt) == (1.0, 50.0)
        assert s.seed == replica_seed(0, 0)  # the sweep seeds every run


@pytest.mark.parametrize("name, t_max, profile, k", [("fig1e", 2000.0, "none", 0.0),
                                                      ("fig1f", 1000.0, "linear", 200.0)])
def test_phase_diagram_grids(name, t_max, profile, k):
    _, runs = expand(name)
    expected = {(round(i / 10, 9), round(j / 10, 9)) for i in range(1, 26) for j in range(1, 26) if i + j <= 26}
    got = [pair(r) for r in runs]
    assert set(got) == expected and len(got) == len(expected)
    assert all(a + b <= 2.6 + 1e-9 for a, b in got)
    assert (0.1, 2.5) in got and (2.5, 0.1) in got and (1.3, 1.3) in got and (1.1, 1.5) in got
    assert (1.4, 1.3) not in got and (2.5, 0.2) not in got and (2.5, 2.5) not in got
    for r in runs:
        s = r.spec
        assert s.model.n_cells == 300 and not s.model.lumen_rescaling and s.model.v_lumen == 100.0
        assert s.resolved()["model"]["v_lumen"] == 100.0
        assert (s.protocol.t_pre, s.protocol.t_max) == (5.0, t_max)
        assert (s.activity.profile, s.activity.k_t1) == (profile, k)
        assert s.seed == replica_seed(0, 0) and r.replica == 0


def test_fig1e_and_fig1f_share_the_grid_and_order():
    assert [pair(r) for r in expand("fig1e")[1]] == [pair(r) for r in expand("fig1f")[1]]


def test_fig2a_rates_replicas_and_the_deterministic_point():
    _, runs = expand("fig2a")
    by_k: dict[float, list] = {}
    for r in runs:
        by_k.setdefault(r.spec.activity.k_t1, []).append(r)
        assert pair(r) == (0.7, 0.5)
        assert r.spec.model.n_cells == 300 and r.spec.model.resolved_v_lumen() == 100.0
        assert r.spec.protocol.t_pre == 5.0
    assert sorted(by_k) == [0.0, 50.0, 100.0, 150.0, 200.0, 250.0]
    (zero,) = by_k.pop(0.0)  # run once, with the no-activity protocol (Methods)
    assert zero.replica == 0
    assert (zero.spec.activity.profile, zero.spec.protocol.t_max) == ("none", 2000.0)
    seeds = None
    for k, group in by_k.items():
        assert len(group) == 100
        assert [r.replica for r in group] == list(range(100))
        assert all((r.spec.activity.profile, r.spec.protocol.t_max) == ("linear", 1000.0) for r in group)
        these = [r.seed for r in group]
        assert len(set(these)) == 100  # replicas differ
        assert these == [replica_seed(0, i) for i in range(100)]
        assert seeds is None or these == seeds  # common seeds across rates
        seeds = these


def test_fig2e_step_profile():
    _, runs = expand("fig2e")
    assert [r.spec.activity.k_t1 for r in runs] == [50.0, 100.0, 150.0, 200.0, 250.0]
    for r in runs:
        s = r.spec
        assert pair(r) == (0.7, 0.5) and s.model.n_cells == 300 and s.model.resolved_v_lumen() == 100.0
        assert (s.activity.profile, s.protocol.t_max) == ("step", 1000.0)
        rule = t1_rule(s)
        rate = functools.partial(activity_level.py_func, profile=PROFILES[rule.profile], amplitude=rule.k0,
                                 t_max=rule.t_max)
        assert rate(0.0) == rate(499.9) == s.activity.k_t1  # k0 for t < 500 ...
        assert rate(500.0) == rate(999.0) == 0.0  # ... then none


def test_suppfig3_rescales_lumen_and_rate_with_cell_number():
    _, runs = expand("suppfig3")
    assert [(r.spec.model.n_cells, pair(r)) for r in runs] == [
        (n, p) for n in (100, 200, 300, 400, 632) for p in FIG1D_PAIRS]  # zipped pairs, no 4x4 cross
    lumens = {}
    for r in runs:
        s = r.spec
        assert s.model.lumen_rescaling and s.model.v_lumen is None
        assert s.activity.rescale_with_n_cells
        assert (s.activity.profile, s.activity.k_t1, s.protocol.t_max) == ("linear", 200.0, 1000.0)
        v = s.resolved()["model"]["v_lumen"]
        assert v == pytest.approx(rescaled_lumen_volume(s.model.n_cells))
        lumens.setdefault(s.model.n_cells, set()).add(v)
        n = s.model.n_cells
        assert t1_rule(s).k0 == pytest.approx(200.0 * (3 * n - 6) / 894)
    assert all(len(v) == 1 for v in lumens.values())
    v = [lumens[n].pop() for n in sorted(lumens)]
    assert v[2] == pytest.approx(100.0, rel=1e-9)  # N_c = 300: the paper's lumen
    assert v[0] == pytest.approx(8.534, abs=1e-3)
    assert all(b > a for a, b in zip(v, v[1:]))  # grows with N_c


def test_suppfig5_300_distinct_instances_per_fig1d_pair():
    _, runs = expand("suppfig5")
    assert {pair(r) for r in runs} == set(FIG1D_PAIRS)
    seed_sets = []
    for p in FIG1D_PAIRS:
        group = [r for r in runs if pair(r) == p]
        assert len(group) == 300 and sorted(r.replica for r in group) == list(range(300))
        seeds = {r.seed for r in group}
        assert len(seeds) == 300
        seed_sets.append(seeds)
    assert all(s == seed_sets[0] for s in seed_sets)
    for r in runs:
        s = r.spec
        assert s.model.n_cells == 300 and s.model.resolved_v_lumen() == 100.0
        assert (s.activity.profile, s.activity.k_t1, s.protocol.t_max) == ("linear", 200.0, 1000.0)
        assert s.output.snapshot_dt is None


def test_fig1e_refined_is_fig1e_on_a_coarse_grid_refined_to_0_05_with_the_early_stop():
    sweep, runs = expand("fig1e_refined")
    _, full = expand("fig1e")
    grid = sweep.refine_grid()
    assert grid.levels == 2 and grid.step == (0.2, 0.2) and grid.n == (13, 13)
    assert len(runs) == 91
    fine = {pair(r) for r in full}
    for r in runs:
        assert pair(r) in fine  # every coarse point is a fig1e point ...
        s = r.spec
        assert s.protocol.stop_when_converged and (s.protocol.t_pre, s.protocol.t_max) == (5.0, 2000.0)
        assert (s.activity.profile, s.model.n_cells, s.model.v_lumen) == ("none", 300, 100.0)
    twin = {pair(r): r for r in full}
    r = runs[0]  # ... with the same spec apart from the name and the early stop
    a = r.spec.model_dump()
    b = twin[pair(r)].spec.model_dump()
    for d in (a, b):
        d.pop("name")
        d["protocol"].pop("stop_when_converged")
    assert a == b


def test_fig1e_fast_is_fig1e_refined_with_the_implicit_lumen_step_refined_to_0_1():
    """The cheap look at Fig. 1e: the runs of fig1e_refined, but the lumen-implicit step at
    dt = 5e-4 and refinement down to 0.1 (one level); nothing else differs."""
    sweep, runs = expand("fig1e_fast")
    ref_sweep, ref_runs = expand("fig1e_refined")
    grid = sweep.refine_grid()
    assert grid.levels == 1 and grid.step == (0.2, 0.2) and grid.n == (13, 13)
    assert [pair(r) for r in runs] == [pair(r) for r in ref_runs]
    for r, ref in zip(runs, ref_runs):
        a, b = r.spec.model_dump(), ref.spec.model_dump()
        assert (a["protocol"]["integrator"], a["protocol"]["dt"]) == ("lumen_implicit", 5e-4)
        assert (b["protocol"]["integrator"], b["protocol"]["dt"]) == ("euler", 1e-4)
        for d in (a, b):
            d.pop("name")
            d["protocol"].pop("integrator")
            d["protocol"].pop("dt")
        assert a == b


def test_fig1e_coarse_is_fig1e_refined_from_a_0_4_grid_refined_to_0_2():
    """Fig. 1e with the default step on one session's budget: the fig1e_refined runs (Euler
    at dt = 1e-4, the early stop) at the points of a 0.4 grid, which are 0.2-grid points of
    fig1e_refined and fig1e_fast, refined once, to 0.2; nothing else differs."""
    sweep, runs = expand("fig1e_coarse")
    _, ref_runs = expand("fig1e_refined")
    grid = sweep.refine_grid()
    assert grid.levels == 1 and grid.step == (0.4, 0.4) and grid.n == (7, 7)
    twin = {pair(r): r for r in ref_runs}
    assert len(runs) == 28 and all(pair(r) in twin for r in runs)
    for r in runs:
        a, b = r.spec.model_dump(), twin[pair(r)].spec.model_dump()
        assert (a["protocol"]["integrator"], a["protocol"]["dt"]) == ("euler", 1e-4)
        a.pop("name")
        b.pop("name")
        assert a == b


@pytest.mark.parametrize("name, n_cells", [("dt_study_nc100", 100), ("dt_study_nc300", 300)])
def test_dt_study_arms_run_the_same_fig1d_points_and_seeds(name, n_cells):
    """Both arms of the time-step study: the four Fig. 1d points, seeds 1-5, the Fig. 1d
    protocol (linear k_T1 from 200, t_max = 1000); Euler at dt = 1e-4 and the lumen-implicit
    step at 5e-4; at Nc = 100 the Methods lumen and rate rescaling."""
    _, runs = expand(name)
    arms = {}
    for run in runs:
        p, m, a = run.spec.protocol, run.spec.model, run.spec.activity
        assert (a.profile, a.k_t1, p.t_max, p.t_pre, m.n_cells) == ("linear", 200.0, 1000.0, 5.0, n_cells)
        assert m.resolved_v_lumen() == pytest.approx(100.0 if n_cells == 300 else rescaled_lumen_volume(100))
        assert a.rescale_with_n_cells == (n_cells == 100)
        arms.setdefault((p.integrator, p.dt), set()).add((pair(run), run.spec.seed))
    want = {(ab, s) for ab in FIG1D_PAIRS for s in range(1, 6)}
    assert arms == {("euler", 1e-4): want, ("lumen_implicit", 5e-4): want}


@pytest.mark.parametrize("name, step", [("suppfig4b", ("euler", 1e-4)), ("suppfig4b_fast", ("lumen_implicit", 5e-4))])
def test_suppfig4b_sweeps_dl_at_the_branched_point(name, step):
    _, runs = expand(name)
    by_dl = {}
    for r in runs:
        s = r.spec
        assert pair(r) == (0.7, 0.5) and (s.activity.profile, s.activity.k_t1, s.protocol.t_max) == ("linear", 200.0, 1000.0)
        assert (s.protocol.integrator, s.protocol.dt) == step
        assert (s.t1.resolution, s.t1.flip_back) == ("split", "decreased")  # the default rules
        by_dl.setdefault(s.t1.dl, set()).add(s.seed)
    assert sorted(by_dl) == [0.05, 0.1, 0.15, 0.2, 0.25]
    seeds = next(iter(by_dl.values()))
    assert len(seeds) == 3 and all(v == seeds for v in by_dl.values())  # the same replicas at every dl


def test_t1_rules_points_and_variants():
    """The issue-12 grid: 9 k_T1 = 0 domain points (t_max 2000), the 4 Fig. 1d points and
    the storm corner (1.5, 0.3) at k_T1 = 200 (t_max 1000), each with the 4 rule variants."""
    _, runs = expand("t1_rules")
    k0 = {(0.5, 1.1), (0.7, 0.7), (0.7, 0.5), (1.5, 0.3), (1.3, 0.4), (1.1, 0.5), (1.2, 0.2), (1.2, 1.2), (0.9, 1.3)}
    active = {*FIG1D_PAIRS, (1.5, 0.3)}
    seen = {}
    for r in runs:
        s = r.spec
        variant = (s.t1.flip_back, s.t1.resolution, s.initial.position_noise)
        if s.activity.k_t1 == 0:
            assert s.activity.profile == "none" and s.protocol.t_max == 2000.0
            key = ("k0", pair(r))
        else:
            assert (s.activity.profile, s.activity.k_t1, s.protocol.t_max) == ("linear", 200.0, 1000.0)
            key = ("k200", pair(r))
        seen.setdefault(key, set()).add(variant)
    assert {p for kind, p in seen if kind == "k0"} == k0
    assert {p for kind, p in seen if kind == "k200"} == active
    variants = {("decreased", "split", 0.0), ("decreased", "forces", 0.0), ("hysteresis", "split", 0.0),
                ("decreased", "split", 0.02)}
    assert all(v == variants for v in seen.values())


def assert_fig4_growth(s):
    """The growing-organoid protocol of Fig. 4: 100 -> 300 cells, tau_d = 2000, tau_g = 1,
    the lumen rescaled (8.534 at the start), the paper's time step."""
    assert s.model.n_cells == 100 and s.model.lumen_rescaling and s.model.v_lumen is None
    assert s.model.resolved_v_lumen() == pytest.approx(rescaled_lumen_volume(100)) == pytest.approx(8.534, abs=1e-3)
    assert s.growth.model_dump() == {"enabled": True, "tau_d": 2000.0, "tau_g": 1.0, "target_n_cells": 300}
    assert (s.protocol.dt, s.protocol.integrator, s.protocol.t_pre) == (1e-4, "euler", 5.0)
    assert s.model.v0_cell == 1.0


@pytest.mark.parametrize("name", sorted(FIG4_RUNS))
def test_fig4_run_specs_grow_from_100_to_300_cells(name):
    """Fig. 4b-e and 4g: the point, growth on to 300, the lumen rescaled, the activity; every
    run has t_max = 3000 (the target stop ends it, expected at t ~ 2200); the active one's
    linear ramp has its own duration, 1000 (k_T1 = 0 from then on, as the paper's reaches
    0 at about 160 cells)."""
    path = preset(name)
    s = load_spec(path)
    (ab, (profile, k), t_max) = FIG4_RUNS[name]
    assert (s.model.alpha, s.model.beta) == ab
    assert_fig4_growth(s)
    assert (s.activity.profile, s.activity.k_t1) == (profile, k)
    assert s.activity.rescale_with_n_cells == (k > 0)
    assert s.protocol.t_max == t_max
    # E[T] = tau_d (H_299 - H_99) = 2204 (a Yule process), s.d. tau_d (sum 1/k^2)^(1/2) = 164
    assert t_max > 2204 + 4.5 * 164
    if k > 0:
        rule = t1_rule(s)
        assert rule.k0 == pytest.approx(200.0 * 294 / 894)  # E(100)/E(300) at the start
        assert s.activity.duration == rule.t_max == 1000.0 and rule.activity_over(1000.0)
    else:
        assert s.activity.duration is None
    text = path.read_text()
    assert "core-hours" in text and "What the paper says" in text and "What we chose" in text


def test_fig4a_four_pairs_of_growing_replicas():
    _, runs = expand("fig4a")
    assert {pair(r) for r in runs} == set(FIG1D_PAIRS)
    seed_sets = []
    for p in FIG1D_PAIRS:
        group = [r for r in runs if pair(r) == p]
        assert sorted(r.replica for r in group) == list(range(10))
        seed_sets.append([r.seed for r in sorted(group, key=lambda r: r.replica)])
        assert len(set(seed_sets[-1])) == 10
    assert all(s == seed_sets[0] for s in seed_sets)  # common seeds across pairs
    base = load_spec(preset("fig4e_growth_only")).model_dump()
    for r in runs:
        s = r.spec
        assert_fig4_growth(s)
        assert (s.activity.profile, s.activity.k_t1, s.activity.rescale_with_n_cells) == ("none", 0.0, False)
        assert s.protocol.t_max == 3000.0
        assert (s.output.trace_dt, s.output.snapshot_dt) == (1.0, 100.0)
        d = s.model_dump()
        for key in ("name", "seed"):
            d.pop(key), base.pop(key, None)
        for section, field in (("model", "alpha"), ("model", "beta"), ("output", "snapshot_dt")):
            d[section].pop(field), base[section].pop(field, None)
        assert d == {k: v for k, v in base.items() if k not in ("name", "seed")}  # the rest is fig4e's


#: the OU-scheme run specs of Fig. 2h-m -> (profile, sigma^(0))
FIG2_OU_RUNS = {"fig2i": ("linear", 0.15), "fig2j": ("linear", 0.35), "fig2l": ("step", 0.15),
                "fig2m": ("step", 0.25)}


@pytest.mark.parametrize("name", sorted(FIG2_OU_RUNS))
def test_fig2_ou_run_specs(name):
    """Fig. 2i, j, l, m: the OU scheme at (0.7, 0.5), N_c = 300, v_lumen = 100, t_max = 1000,
    the paper's T1 threshold 0.01 and tau = 1, no active rate; sigma(t) of the panel."""
    path = preset(name)
    s = load_spec(path)
    assert (s.model.alpha, s.model.beta, s.model.n_cells, s.model.v_lumen) == (0.7, 0.5, 300, 100.0)
    assert (s.protocol.dt, s.protocol.t_max, s.t1.dl, s.t1.resolution) == (1e-4, 1000.0, 0.01, "split")
    a = s.activity
    assert (a.scheme, a.profile, a.sigma, a.tau, a.k_t1) == ("ou", *FIG2_OU_RUNS[name], 1.0, 0.0)
    rule = t1_rule(s)
    assert rule.level(0.0) == a.sigma and rule.level(999.0) == (pytest.approx(a.sigma * 1e-3)
                                                                  if a.profile == "linear" else 0.0)
    text = path.read_text()
    assert "core-hours" in text and "What the paper says" in text and "What we chose" in text


def test_fig2_ou_sweep_covers_both_profiles_and_the_paper_sigmas():
    _, runs = expand("fig2_ou")
    got = {(r.spec.activity.profile, r.spec.activity.sigma) for r in runs}
    assert got == {(p, s) for p in ("linear", "step") for s in (0.05, 0.15, 0.25, 0.35)}
    assert {(p, s) for p, s in FIG2_OU_RUNS.values()} <= got
    assert all(r.spec.activity.scheme == "ou" and r.spec.t1.dl == 0.01 for r in runs)


def test_configs_are_filed_by_purpose():
    assert sorted(p.name for p in CONFIGS.iterdir()) == sorted(FOLDERS)
    assert {p.stem for p in (CONFIGS / "examples").glob("*.yaml")} == {"demo", "demo_sweep", "smoke"}
    assert all(p.stem.startswith(("fig", "suppfig")) for p in (CONFIGS / "paper").glob("*.yaml"))


def test_old_flat_names_load_from_the_new_place_with_a_note(capsys):
    sweep, where = load_sweep(CONFIGS / "smoke.yaml")
    assert where == CONFIGS / "examples" and sweep.name == "smoke"
    assert len(expand_sweep(sweep, where)) == RUN_COUNTS["smoke"]  # base: resolved beside the new file
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"organoid: note: {CONFIGS / 'smoke.yaml'} has moved to {CONFIGS / 'examples' / 'smoke.yaml'}; "
                   f"the old name goes in the next release"]
    assert load_spec(CONFIGS / "fig1d_branched.yaml").name == "fig1d_branched"
    assert "configs/paper/fig1d_branched.yaml" in capsys.readouterr().err
