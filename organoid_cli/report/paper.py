"""What the paper states about single shapes, as one table, and how a run compares.

Every entry of :data:`STATEMENTS` is one statement of the paper (Rozman, Krajnc &
Ziherl; the Results text and the Fig. 1 caption) with the sentence it comes from, the
runs it speaks about (a condition on the catalog row) and what it expects of them.  The
report puts the expectation beside our result for every run a statement matches and
counts the agreements (docs/guide.md "Checked against the paper" compares the same points by
hand).

Scope.  The paper's statements are made at N_c = 300 with v_lumen = 100.  A run there is
compared at scope ``paper``.  The paper also states that with the Methods rescaling of
the lumen the morphology "does not change significantly with the cell number N_c even
if N_c is halved or doubled" (Supplementary Fig. 3): a run with the rescaled lumen at
150 <= N_c <= 600 is compared at scope ``rescaled``.  A rescaled run outside that range
(the demo's N_c = 100) is compared at scope ``beyond`` and counted apart: the paper
makes no claim there.  Runs with another lumen, growing runs and runs of the OU
line-tension scheme are not compared.

The words "about" and "around" of the domain rules are read with a margin: a point
within :data:`DOMAIN_MARGIN` of a domain boundary is not compared with that domain.
The tolerances of the quantitative statements are ours, not the paper's; each entry
says which it uses.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

#: how close (in tension units) to a boundary of a k_T1 = 0 domain a point may lie and
#: still be compared with it ("larger than about 1.9")
DOMAIN_MARGIN = 0.05
#: |v - Eq. 2| that counts as agreement with the Fig. 1g line: the paper reports that the
#: standard deviation of v over replicas "never exceeds about 0.04" (Supp. Fig. 5b)
V_LINE_TOLERANCE = 0.05
#: relative tolerance of the h(c) intercept n against the flat hexagonal height h0
INTERCEPT_TOLERANCE = 0.10
#: absolute tolerance of the h(c) slope k against lambda1 + lambda2 (alpha - beta)
SLOPE_TOLERANCE = 0.05
#: the N_c range of the Supplementary Fig. 3 statement (halved or doubled 300)
RESCALED_RANGE = (150, 600)
SCOPES = ("paper", "rescaled", "beyond")
SCOPE_TEXT = {"paper": "N_c = 300, v_lumen = 100 (the paper's)",
              "rescaled": "rescaled lumen, N_c halved to doubled (Supp. Fig. 3: morphology unchanged)",
              "beyond": "rescaled lumen outside N_c 150-600: no claim of the paper, counted apart"}
#: the non-physical statement is met by a shape labelled non-physical or a run stopped unstable
NONPHYSICAL_OUTCOMES = ("non-physical", "unstable")

SUPP_FIG3 = ("with an appropriate rescaling of the preferred lumen volume v_lumen (Methods), the type of "
             "organoid morphology does not change significantly with the cell number N_c even if N_c is "
             "halved or doubled")


@dataclass(frozen=True)
class Statement:
    """One statement: where it is in the paper, the sentence, which runs it covers, what
    it expects (text) and how ours is judged (``judge(row) -> (ours text, agrees)``)."""

    key: str
    where: str
    sentence: str
    applies: Callable[[dict], bool]
    expect: Callable[[dict], str]
    judge: Callable[[dict], tuple[str, bool]]
    tolerance: str = ""


# ----------------------------------------------------------------------------- helpers


def _num(row: dict, key: str) -> float:
    try:
        value = float(row.get(key))
    except (TypeError, ValueError):
        return math.nan
    return value


def _s(row: dict) -> float:
    return _num(row, "alpha") + _num(row, "beta")


def outcome(row: dict) -> str | None:
    """Our result of a run as a label: its label, ``unstable`` for a run stopped as
    unstable, None for a run without a result (pending, error, not classified)."""
    if row.get("status") == "unstable":
        return "unstable"
    label = row.get("label")
    return label if isinstance(label, str) and label else None


def _labelled(row: dict) -> bool:
    return outcome(row) is not None


def _physical_shape(row: dict) -> bool:
    return row.get("status") in ("finished", "converged") and outcome(row) not in (None, *NONPHYSICAL_OUTCOMES)


def _label_judge(expected: tuple[str, ...]) -> Callable[[dict], tuple[str, bool]]:
    def judge(row: dict) -> tuple[str, bool]:
        ours = outcome(row) or "none"
        return ours, ours in expected
    return judge


def _at(alpha: float, beta: float) -> Callable[[dict], bool]:
    return lambda row: (_labelled(row) and abs(_num(row, "alpha") - alpha) < 1e-6
                        and abs(_num(row, "beta") - beta) < 1e-6)


def _k(value: float) -> Callable[[dict], bool]:
    """k_T1^(0) = value (with the paper's linear profile when active)."""
    def ok(row: dict) -> bool:
        if abs(_num(row, "k_t1") - value) > 1e-9:
            return False
        return value == 0 or row.get("profile") == "linear"
    return ok


def _both(*conds: Callable[[dict], bool]) -> Callable[[dict], bool]:
    return lambda row: all(c(row) for c in conds)


def _fixed(text: str) -> Callable[[dict], str]:
    return lambda row: text


# ----------------------------------------------------------------------------- quantitative


def _v_line(row: dict) -> tuple[float, str]:
    """(Eq. 2 at this run, what V_mid it used): the paper's 223 at N_c = 300, else the
    run's own midplane volume (Eq. 2 is v = 6 sqrt(pi) V / (N_c a0)^(3/2))."""
    from ..analysis.theory import V_MIDPLANE, reduced_volume_line

    n = _num(row, "n_cells")
    v_mid = V_MIDPLANE if n == 300 else _num(row, "midplane_volume")
    return float(reduced_volume_line(_s(row), n, v_mid)), ("223 (paper)" if n == 300 else f"{v_mid:.0f} (this shape)")


def _v_expect(row: dict) -> str:
    line, v_mid = _v_line(row)
    return f"v = {line:.3f} (Eq. 2, V_mid = {v_mid})"


def _v_judge(row: dict) -> tuple[str, bool]:
    v = _num(row, "shape_reduced_volume")
    line, _ = _v_line(row)
    return f"v = {v:.3f}", abs(v - line) <= V_LINE_TOLERANCE


def _has(*keys: str) -> Callable[[dict], bool]:
    return lambda row: all(math.isfinite(_num(row, k)) for k in keys)


def _fit_expect(row: dict) -> str:
    from ..analysis.theory import flat_height, slope_line

    return (f"n = {float(flat_height(_s(row))):.3f}, "
            f"k = {float(slope_line(_num(row, 'alpha'), _num(row, 'beta'))):.3f}")


def _fit_judge(row: dict) -> tuple[str, bool]:
    from ..analysis.theory import flat_height, slope_line

    n, k = _num(row, "fit_n"), _num(row, "fit_k")
    h0 = float(flat_height(_s(row)))
    line = float(slope_line(_num(row, "alpha"), _num(row, "beta")))
    ok = abs(n - h0) <= INTERCEPT_TOLERANCE * h0 and abs(k - line) <= SLOPE_TOLERANCE
    return f"n = {n:.3f}, k = {k:.3f}", ok


def _delta_expect(row: dict) -> str:
    return "delta > 0" if _num(row, "alpha") > _num(row, "beta") else "delta < 0"


def _delta_judge(row: dict) -> tuple[str, bool]:
    d = _num(row, "delta")
    return f"delta = {d:+.3f}", math.copysign(1.0, d) == math.copysign(1.0, _num(row, "alpha") - _num(row, "beta"))


# ----------------------------------------------------------------------------- the table

_M = DOMAIN_MARGIN
FIG1D_CAPTION = ("Panel d shows model organoids at the same N_c and v_lumen but with k_T1^(0) = 200: Spherical "
                 "(alpha = 1.2, beta = 1.2), stomatocyte (alpha = 0.5, beta = 1.1), budded (alpha = 1.1, "
                 "beta = 0.5), and branched (alpha = 0.7, beta = 0.5) morphologies.")
MOVIE1 = ("The simulations start from a spherical shape and result in a spherical (alpha = 1.2, beta = 1.2), "
          "stomatocyte (alpha = 0.5, beta = 1.1), and budded (alpha = 1.5, beta = 0.3) morphology.")


def _point(key: str, where: str, sentence: str, k: float, alpha: float, beta: float, label: str) -> Statement:
    return Statement(key, where, sentence, _both(_k(k), _at(alpha, beta)), _fixed(label), _label_judge((label,)))


#: Every statement the report compares with, in the order the report lists them.
STATEMENTS: tuple[Statement, ...] = (
    Statement("k0-spherical", "Results, Fig. 1e",
              "spherical shapes occupy the region where the tissue tension defined by alpha + beta is larger "
              "than about 1.9",
              _both(_k(0.0), _labelled, lambda r: _s(r) > 1.9 + _M), _fixed("spherical"),
              _label_judge(("spherical",))),
    Statement("k0-budded", "Results, Fig. 1e",
              "budded shapes emerge at alpha larger than about 1 and beta smaller than about 0.6",
              _both(_k(0.0), _labelled, lambda r: _num(r, "alpha") > 1 + _M and _num(r, "beta") < 0.6 - _M
                    and _s(r) < 1.9 - _M), _fixed("budded"), _label_judge(("budded",))),
    Statement("k0-stomatocyte", "Results, Fig. 1e",
              "stomatocytes occur in the region where alpha + beta is smaller than 1.9 but larger than around "
              "0.9 and alpha is less than about 1",
              _both(_k(0.0), _labelled, lambda r: 0.9 + _M < _s(r) < 1.9 - _M and _num(r, "alpha") < 1 - _M),
              _fixed("stomatocyte"), _label_judge(("stomatocyte",))),
    Statement("k0-nonphysical", "Results, Fig. 1e",
              "at tissue tensions alpha + beta that are smaller than about 0.9 we find model organoids containing "
              "one or more cells of anomalous, non-physical shape, or else the organoids start to self-overlap",
              _both(_k(0.0), _labelled, lambda r: _s(r) < 0.9 - _M), _fixed("non-physical (or unstable)"),
              _label_judge(NONPHYSICAL_OUTCOMES)),
    _point("fig1c-spherical", "Supp. Movie 1 (Fig. 1c)", MOVIE1, 0.0, 1.2, 1.2, "spherical"),
    _point("fig1c-stomatocyte", "Supp. Movie 1 (Fig. 1c; the caption's (0.7, 0.5) contradicts it)", MOVIE1,
           0.0, 0.5, 1.1, "stomatocyte"),
    _point("fig1c-budded", "Supp. Movie 1 (Fig. 1c)", MOVIE1, 0.0, 1.5, 0.3, "budded"),
    _point("fig1d-spherical", "Fig. 1d caption", FIG1D_CAPTION, 200.0, 1.2, 1.2, "spherical"),
    _point("fig1d-stomatocyte", "Fig. 1d caption", FIG1D_CAPTION, 200.0, 0.5, 1.1, "stomatocyte"),
    _point("fig1d-budded", "Fig. 1d caption", FIG1D_CAPTION, 200.0, 1.1, 0.5, "budded"),
    _point("fig1d-branched", "Fig. 1d caption", FIG1D_CAPTION, 200.0, 0.7, 0.5, "branched"),
    Statement("fig1g-line", "Results, Fig. 1g (Eq. 2)",
              "The numerically obtained dependence agrees well with the analytical prediction [of the reduced "
              "volume of non-spherical shapes, Eq. 2]",
              _both(_physical_shape, lambda r: outcome(r) != "spherical",
                    _has("shape_reduced_volume", "midplane_volume")),
              _v_expect, _v_judge, tolerance=f"|v - Eq. 2| <= {V_LINE_TOLERANCE:g} (ours)"),
    Statement("fig3-fits", "Results, Fig. 3 (Supp. Fig. 10)",
              "the vertical intercept n can be described by the above analytical solution for hexagonal cells in "
              "a flat epithelium n = (2^(1/3)/3^(1/6)) (alpha + beta)^(2/3), whereas the slope k can be "
              "approximated by lambda1 + (alpha - beta) lambda2 ... (These two observations only apply to "
              "organoids with alpha + beta < 1.9.)",
              _both(_physical_shape, lambda r: _s(r) < 1.9, _has("fit_n", "fit_k")), _fit_expect, _fit_judge,
              tolerance=f"|n - h0| <= {INTERCEPT_TOLERANCE:.0%} of h0 and |k - line| <= {SLOPE_TOLERANCE:g} (ours)"),
    Statement("fig3-delta-sign", "Results, Fig. 3c",
              "the sign of delta agrees with the sign of the modulus of the curvature-thickness coupling "
              "alpha - beta",
              _both(_physical_shape, lambda r: outcome(r) != "spherical", _has("delta"),
                    lambda r: abs(_num(r, "alpha") - _num(r, "beta")) > 1e-9),
              _delta_expect, _delta_judge),
)


# ----------------------------------------------------------------------------- comparing


def scope_of(row: dict) -> str | None:
    """The scope (SCOPES) at which a catalog row is compared with the paper, or None."""
    from ..model.protocol import rescaled_lumen_volume

    if str(row.get("growth")).lower() in ("true", "1") or row.get("activity_scheme") == "ou":
        return None
    n, v = _num(row, "n_cells"), _num(row, "v_lumen_target")
    if not (math.isfinite(n) and math.isfinite(v)):
        return None
    if n == 300 and abs(v - 100.0) < 1e-6:
        return "paper"
    try:
        rescaled = rescaled_lumen_volume(n)
    except ValueError:
        return None
    if abs(v - rescaled) > 1e-6 * max(1.0, rescaled):
        return None
    return "rescaled" if RESCALED_RANGE[0] <= n <= RESCALED_RANGE[1] else "beyond"


def compare_row(row: dict) -> list[dict[str, Any]]:
    """Every statement that speaks about one run (a catalog row as a dict): key, where,
    sentence, scope, expected, ours, agrees, tolerance."""
    scope = scope_of(row)
    if scope is None:
        return []
    out = []
    for st in STATEMENTS:
        try:
            if not st.applies(row):
                continue
            ours, agrees = st.judge(row)
            out.append({"key": st.key, "where": st.where, "sentence": st.sentence, "scope": scope,
                        "expected": st.expect(row), "ours": ours, "agrees": bool(agrees),
                        "tolerance": st.tolerance, "run_id": row.get("run_id")})
        except (TypeError, ValueError):
            continue
    return out


def compare_catalog(df) -> list[dict[str, Any]]:
    """:func:`compare_row` of every row of a catalog, in catalog order."""
    rows = df.to_dict("records")
    return [c for row in rows for c in compare_row(row)]


def agreement(comparisons: list[dict]) -> dict[str, dict[str, int]]:
    """scope -> {"compared": n, "agree": m} (scopes without comparisons left out)."""
    out: dict[str, dict[str, int]] = {}
    for c in comparisons:
        s = out.setdefault(c["scope"], {"compared": 0, "agree": 0})
        s["compared"] += 1
        s["agree"] += int(c["agrees"])
    return {k: out[k] for k in SCOPES if k in out}


def per_statement(comparisons: list[dict]) -> list[dict[str, Any]]:
    """One row per statement that matched a run: key, where, sentence, tolerance and
    compared / agree per scope."""
    rows = []
    for st in STATEMENTS:
        mine = [c for c in comparisons if c["key"] == st.key]
        if mine:
            rows.append({"key": st.key, "where": st.where, "sentence": st.sentence, "tolerance": st.tolerance,
                         "counts": agreement(mine)})
    return rows
