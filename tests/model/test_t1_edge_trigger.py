"""The apical and min length measures of the passive threshold (t1.length) and the
per-edge trigger (t1.edge_trigger), issue 39 hypothesis 2.

Shell: N_c = 100, alpha = beta = 1.2, relaxed 5000 steps at dt = 1e-4 with passive T1s
(as tests/model/test_t1.py).  Junctions are hand-built: the apical and the basal edge
of one junction set to chosen lengths along the junction's own direction, centred on
their midpoints, so that every measure is known exactly.
"""
from __future__ import annotations

import numpy as np
import pytest

from organoid_cli import Tissue, check_invariants
from organoid_cli.kernels import params as kp
from organoid_cli.model.dynamics import Integrator, Mechanics, T1Rule
from organoid_cli.model.initial import spherical_shell
from organoid_cli.model.protocol import rescaled_lumen_volume
from organoid_cli.model.rearrange import junction_lengths
from organoid_cli.model.spec import spec_from_dict
from organoid_cli.simulate import t1_rule

NC = 100
MECH = Mechanics(1.2, 1.2, 100.0, 100.0, v_lumen=rescaled_lumen_volume(NC))
DT = 1e-4


def _clone(t: Tissue) -> Tissue:
    return Tissue(t.pos.copy(), t.rings.copy(), t.n_sides.copy(), t.junctions.copy(), t.v0_cell.copy(),
                  t.alias.copy(), t.in_rosette.copy(), t.face_centre)


def _integrator(tissue, length="mean", edge_trigger=0.0, passive=True, rosette_time=2e-3):
    rule = T1Rule(passive=passive, dl=0.15, length=length, edge_trigger=edge_trigger, rosette_time=rosette_time)
    return Integrator(tissue, MECH, rule, dt=DT, seed=0, t0=0.0)


@pytest.fixture(scope="module")
def relaxed():
    tis = Tissue.from_csr(*spherical_shell(NC, v_lumen=rescaled_lumen_volume(NC)))
    integ = _integrator(tis)
    assert integ.advance(5000) == (0, 5000)
    integ.resolve_rosettes()
    check_invariants(tis)
    return tis


def _set_edges(tis, e, apical, basal):
    """Junction e with apical edge length ``apical`` and basal edge length ``basal``, each
    along the junction's current apical direction, centred on its old midpoint."""
    nv = tis.n_verts
    j, k = (int(x) for x in tis.junctions[e, :2])
    direction = tis.pos[j] - tis.pos[k]
    direction /= np.linalg.norm(direction)
    for off, length in ((0, apical), (nv, basal)):
        mid = 0.5 * (tis.pos[j + off] + tis.pos[k + off])
        tis.pos[j + off], tis.pos[k + off] = mid + 0.5 * length * direction, mid - 0.5 * length * direction
    tis.topology_changed()


def _median_junction(tis):
    return int(np.argsort(junction_lengths(tis))[len(tis.junctions) // 2])


def _flipped(tis, e, pair):
    return bool(tis.in_rosette[e]) or frozenset(tis.junctions[e, 2:4].tolist()) != pair


@pytest.mark.parametrize("apical, basal, flips", [
    # (l_a, l_b): which measures put the junction below dl = 0.15
    (0.10, 0.30, {"mean": False, "apical": True, "min": True}),
    (0.30, 0.10, {"mean": False, "apical": False, "min": True}),
    (0.10, 0.18, {"mean": True, "apical": True, "min": True}),
])
def test_length_measures_of_the_passive_threshold(relaxed, apical, basal, flips):
    """t1.length apical (l = l_a) and min (l = min(l_a, l_b)) beside the mean: the
    measured lengths are exact, and one step with the junction "decreased" (previous
    length inf) flips it exactly under the measures that put it below dl."""
    for length, expected in flips.items():
        tis = _clone(relaxed)
        e = _median_junction(tis)
        _set_edges(tis, e, apical, basal)
        value = {"mean": 0.5 * (apical + basal), "apical": apical, "min": min(apical, basal)}[length]
        assert junction_lengths(tis, length)[e] == pytest.approx(value, abs=1e-12)
        integ = _integrator(tis, length=length)
        integ.prev_len[e] = np.inf
        pair = frozenset(tis.junctions[e, 2:4].tolist())
        assert integ.advance(1) == (0, 1)
        assert _flipped(tis, e, pair) == expected, (length, apical, basal)
        check_invariants(tis, check_volumes=False)
        assert {"mean": "(l_a + l_b)/2", "apical": "l = l_a", "min": "min(l_a, l_b)"}[length] in integ.rule.describe()


def test_edge_trigger_flips_a_junction_with_one_short_edge_whatever_its_length(relaxed):
    """An apical edge of 0.005 under a basal edge of 0.6 (mean 0.30, twice dl): with
    t1.edge_trigger = 0.01 one step starts a passive T1 even though the junction's length
    did not decrease (previous length 0); without the trigger nothing happens.  The same
    for a short basal edge."""
    for apical, basal in ((0.005, 0.6), (0.6, 0.005)):
        for trigger, expected in ((0.0, False), (0.01, True)):
            tis = _clone(relaxed)
            e = _median_junction(tis)
            _set_edges(tis, e, apical, basal)
            integ = _integrator(tis, edge_trigger=trigger)
            integ.prev_len[e] = 0.0  # the "decreased" test fails
            pair = frozenset(tis.junctions[e, 2:4].tolist())
            passive_before = integ.t1_counts()["t1_passive"]
            assert integ.advance(1) == (0, 1)
            assert _flipped(tis, e, pair) == expected, (apical, basal, trigger)
            assert integ.t1_counts()["t1_passive"] - passive_before == int(expected)
            check_invariants(tis, check_volumes=False)
    assert "l_a or l_b < 0.01" in _integrator(_clone(relaxed), edge_trigger=0.01).rule.describe()
    assert "l_a or l_b" not in _integrator(_clone(relaxed)).rule.describe()


def test_fresh_junction_is_exempt_until_both_edges_were_once_longer(relaxed):
    """The junction a rosette leaves (split to 5e-4, below the trigger) is exempt: it does
    not flip again at once.  It is armed once both its edges exceed the trigger, and then
    flips when one edge is short again."""
    tis = _clone(relaxed)
    e = _median_junction(tis)
    _set_edges(tis, e, 0.005, 0.6)
    integ = _integrator(tis, edge_trigger=0.01)
    assert integ.advance(1) == (0, 1) and tis.in_rosette[e]
    assert integ.edge_exempt[e] == 0  # the junction in the rosette: exempt only from its resolution on
    assert integ.advance(25) == (0, 25)  # rosette_time 2e-3 = 20 steps: resolved, split by 5e-4
    assert not tis.in_rosette[e] and integ.edge_exempt[e] == 1
    passive = integ.t1_counts()["t1_passive"]
    la = np.linalg.norm(tis.pos[tis.junctions[e, 0]] - tis.pos[tis.junctions[e, 1]])
    assert la < 0.01  # still below the trigger, and left alone
    _set_edges(tis, e, 0.02, 0.02)  # both edges once longer than 0.01 ...
    assert integ.advance(1) == (0, 1)
    assert integ.edge_exempt[e] == 0 and integ.t1_counts()["t1_passive"] == passive
    _set_edges(tis, e, 0.004, 0.5)  # ... armed: a short edge flips it again
    pair = frozenset(tis.junctions[e, 2:4].tolist())
    assert integ.advance(1) == (0, 1)
    assert _flipped(tis, e, pair) and integ.t1_counts()["t1_passive"] == passive + 1
    check_invariants(tis, check_volumes=False)


def test_many_edge_triggered_t1s_keep_the_mesh_valid(relaxed):
    """A trigger of 0.35 (the median apical edge of this shell is about 0.6) fires on many
    junctions at once: 2000 steps with the invariants checked every 100 (rings, junction
    table, volumes as the faces give them)."""
    tis = _clone(relaxed)
    integ = _integrator(tis, edge_trigger=0.35)
    for _ in range(20):
        code, steps = integ.advance(100)
        assert (code, steps) == (0, 100)
        check_invariants(tis, check_volumes=False)
    assert integ.t1_counts()["t1_passive"] >= 20
    integ.resolve_rosettes()
    check_invariants(tis)


def test_spec_options_reach_the_rule_and_the_record():
    spec = spec_from_dict({"model": {"n_cells": 32}, "t1": {"length": "min", "edge_trigger": 0.01}})
    rule = t1_rule(spec)
    assert (rule.length, rule.edge_trigger) == ("min", 0.01)
    assert kp.LENGTHS["min"] == kp.LENGTH_MIN and kp.LENGTHS["apical"] == kp.LENGTH_APICAL
    with pytest.raises(Exception, match="edge_trigger"):
        spec_from_dict({"model": {"n_cells": 32}, "t1": {"edge_trigger": -0.1}})
