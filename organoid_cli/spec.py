"""Run specifications: pydantic models, YAML loading, dotted-key overrides.

A run spec holds every model and protocol parameter of the paper (Rozman, Krajnc &
Ziherl, Methods) with the paper's values as defaults.  Units follow MODEL.md: lengths
in V_cell^(1/3), energies in Gamma_l V_cell^(2/3), time in tau_0 = 1/(Gamma_l mu).
"""
from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, Optional

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator


class SpecError(ValueError):
    """A run spec that cannot be used; the message is one line naming the field."""


def check_multiple(value: float, dt: float, name: str) -> None:
    """Raise ValueError unless ``value`` is a whole number of time steps ``dt`` (to 1e-9)."""
    steps = value / dt
    if abs(steps - round(steps)) > 1e-9 * max(1.0, steps):
        raise ValueError(f"{name}: {value:g} is not a whole number of time steps dt = {dt:g}")


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True)


class ModelParams(_Strict):
    """Mechanical parameters (dimensionless, MODEL.md "Energy")."""

    n_cells: int = Field(300, ge=12, description="number of cells N_c")
    alpha: float = Field(1.2, ge=0.0, description="apical tension alpha = Gamma_a / Gamma_l")
    beta: float = Field(1.2, ge=0.0, description="basal tension beta = Gamma_b / Gamma_l")
    v_lumen: Optional[float] = Field(
        100.0, gt=0.0, description="preferred lumen volume in cell volumes; null with lumen_rescaling"
    )
    lumen_rescaling: bool = Field(
        False, description="derive v_lumen from n_cells by the Methods rescaling (v(300) = 100)"
    )
    k_cell: float = Field(100.0, ge=0.0, description="cell-volume modulus K_cell (no factor 1/2)")
    k_lumen: float = Field(100.0, ge=0.0, description="lumen-volume modulus K_lumen (no factor 1/2)")
    v0_cell: float = Field(1.0, gt=0.0, description="preferred cell volume V0")

    @model_validator(mode="after")
    def _lumen(self) -> "ModelParams":
        if not self.lumen_rescaling and self.v_lumen is None:
            raise ValueError("model.v_lumen: required unless lumen_rescaling is true")
        return self

    def resolved_v_lumen(self) -> float:
        """The preferred lumen volume in force (after the Methods rescaling, if asked)."""
        if self.lumen_rescaling:
            from .protocol import rescaled_lumen_volume

            return rescaled_lumen_volume(self.n_cells)
        return float(self.v_lumen)


class ProtocolParams(_Strict):
    """Time integration and protocol (MODEL.md "Dynamics")."""

    dt: float = Field(1e-4, gt=0.0, description="Euler time step in tau_0")
    integrator: Literal["euler", "lumen_implicit"] = Field(
        "euler", description="euler: explicit Euler (the paper's); lumen_implicit: the lumen-volume term "
                             "linearly implicit (Sherman-Morrison), the rest explicit, stable at dt about 10x "
                             "larger (MODEL.md \"Time-step stability\")")
    t_pre: float = Field(5.0, ge=0.0, description="pre-relaxation time at k_T1 = 0")
    t_max: float = Field(2000.0, ge=0.0, description="length of the main phase")
    max_step: float = Field(
        0.5, gt=0.0, description="largest vertex displacement per step before the run is declared unstable"
    )
    rise_window: int = Field(
        100, ge=4, description="window (steps) of the rising-energy test: unstable when over a quarter of it rose"
    )
    stop_when_converged: bool = Field(
        True, description="end the main phase early (status converged) once the activity is over and the shape "
                          "has converged (see converge_*); false runs every run to t_max")
    converge_window: float = Field(
        50.0, gt=0.0, description="time window of the convergence test, checked at its multiples of the main "
                                  "phase (rounded up to a multiple of output.trace_dt)")
    converge_energy: float = Field(
        1e-7, gt=0.0, description="converged: |w(t) - w(t - window)| <= converge_energy |w(t)|")
    converge_displacement: float = Field(
        1e-3, gt=0.0, description="converged: no vertex moved farther than this over the window [V_cell^(1/3)]")

    @model_validator(mode="after")
    def _dt_small(self) -> "ProtocolParams":
        if self.dt > max(self.t_pre, self.t_max, 1e-300) and (self.t_pre + self.t_max) > 0:
            raise ValueError("protocol.dt: larger than the whole run")
        for name in ("t_pre", "t_max"):
            check_multiple(getattr(self, name), self.dt, f"protocol.{name}")
        return self


class InitialParams(_Strict):
    """Initial spherical shell (MODEL.md "Initial shell")."""

    shell_seed: int = Field(0, ge=0, description="seed of the Thomson multi-starts")
    thomson_starts: int = Field(8, ge=1, description="number of seeded Thomson starts")
    min_junction: float = Field(
        0.05, ge=0.0, description="junctions of the initial shell shorter than this are flipped before the run"
    )
    position_noise: float = Field(
        0.0, ge=0.0, le=0.2, description="standard deviation of an independent Gaussian displacement of every "
                                         "vertex coordinate of the initial shell [V_cell^(1/3)], seeded by the "
                                         "run's seed (0: the exact dual shell)")


class T1Params(_Strict):
    """Threshold T1 scheme (MODEL.md "T1 transitions")."""

    passive: bool = Field(True, description="passive T1s: l < dl and l decreased over the last step")
    dl: float = Field(0.15, gt=0.0, description="passive threshold delta l on the junction length l")
    length: Literal["mean", "midplane"] = Field(
        "mean", description="junction length of the passive threshold: mean, l = (l_apical + l_basal)/2; "
                            "midplane, the edge between the midplane vertices (a + b)/2")
    rosette_time: float = Field(2e-3, gt=0.0, description="time a rosette (merged 4-fold vertex) lasts")
    split_length: float = Field(5e-4, gt=0.0, description="length of the fresh junction when a rosette resolves")
    flip_back: Literal["decreased", "hysteresis"] = Field(
        "decreased", description="rule against flip-back of fresh junctions: decreased (a passive T1 needs l to "
                                 "have decreased over the last step) or hysteresis (moreover a fresh junction is "
                                 "exempt until it has once been longer than dl)")
    resolution: Literal["split", "forces", "forces_fastest"] = Field(
        "split", description="how a rosette ends after rosette_time: split (the new junction, the paper's); forces "
                             "(the new junction if the forces open it, else the old one if they open that, else "
                             "held for another rosette_time); forces_fastest (whichever of the two opens faster, "
                             "else held)")


class ActivityParams(_Strict):
    """Active T1 rate k_T1(t) of the main phase (Results, Methods)."""

    profile: Literal["none", "constant", "linear", "step"] = Field(
        "none", description="linear: k0 (t_max - t)/t_max; step: k0 then 0 at t_max/2; constant: k0")
    k_t1: float = Field(0.0, ge=0.0, description="k_T1^(0), the rate at t = 0 [1/tau_0]")
    rescale_with_n_cells: bool = Field(
        False, description="k_T1 -> k_T1 E(N_c)/E(300), E = 3 N_c - 6 junctions (Methods)")

    @model_validator(mode="after")
    def _profile(self) -> "ActivityParams":
        if self.profile == "none" and self.k_t1 > 0.0:
            raise ValueError(f"activity.profile: 'none' with k_t1 = {self.k_t1:g}; choose constant, linear or step")
        return self

    def rate_scale(self, n_cells: int) -> float:
        """Factor E(N_c)/E(300) when rescaling is on, else 1."""
        from .protocol import junction_rate_scale

        return junction_rate_scale(n_cells) if self.rescale_with_n_cells else 1.0


class OutputParams(_Strict):
    """What is recorded."""

    trace_dt: float = Field(1.0, gt=0.0, description="time between trace rows")
    snapshot_dt: Optional[float] = Field(None, gt=0.0, description="time between stored snapshots (null: none)")


class RunSpec(_Strict):
    """One simulation: model + protocol + initial shell + output."""

    name: str = Field("run", description="free label")
    seed: int = Field(0, ge=0, description="seed of every random draw of the run")
    model: ModelParams = Field(default_factory=ModelParams)
    protocol: ProtocolParams = Field(default_factory=ProtocolParams)
    initial: InitialParams = Field(default_factory=InitialParams)
    t1: T1Params = Field(default_factory=T1Params)
    activity: ActivityParams = Field(default_factory=ActivityParams)
    output: OutputParams = Field(default_factory=OutputParams)

    @model_validator(mode="after")
    def _output_on_steps(self) -> "RunSpec":
        check_multiple(self.output.trace_dt, self.protocol.dt, "output.trace_dt")
        if self.output.snapshot_dt is not None:
            check_multiple(self.output.snapshot_dt, self.protocol.dt, "output.snapshot_dt")
        return self

    def resolved(self) -> dict[str, Any]:
        """The full spec with every default filled in and derived values resolved."""
        d = self.model_dump(mode="json")
        d["model"]["v_lumen"] = self.model.resolved_v_lumen()
        return d

    def to_json(self) -> str:
        return json.dumps(self.resolved(), sort_keys=True)


def _first_error_line(err: ValidationError) -> str:
    e = err.errors()[0]
    loc = ".".join(str(p) for p in e["loc"]) or "spec"
    msg = e["msg"]
    if e["type"] == "extra_forbidden":
        msg = "unknown key"
    if e["type"] == "value_error":
        # our validators name the full dotted field themselves
        text = str(e.get("ctx", {}).get("error", msg))
        if re.match(r"^[a-z_][a-z_0-9]*(\.[a-z_0-9]+)+: ", text):
            return text
        msg = text
    return f"{loc}: {msg}"


def parse_value(text: str) -> Any:
    """Parse the value of a --set override as YAML (numbers, booleans, null, strings)."""
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def apply_overrides(data: dict, overrides: list[str]) -> dict:
    """Apply ``dotted.key=value`` overrides to a nested dict (in place; returns it)."""
    for item in overrides:
        if "=" not in item:
            raise SpecError(f"--set {item!r}: expected dotted.key=value")
        key, value = item.split("=", 1)
        parts = key.strip().split(".")
        if not all(parts):
            raise SpecError(f"--set {item!r}: empty key")
        node = data
        for p in parts[:-1]:
            child = node.get(p)
            if child is None:
                child = node[p] = {}
            if not isinstance(child, dict):
                raise SpecError(f"{key}: {p} is not a section")
            node = child
        node[parts[-1]] = parse_value(value)
    return data


def spec_from_dict(data: Any, overrides: list[str] | None = None) -> RunSpec:
    """Validate a spec dict (plus overrides); raise SpecError with one line naming the field."""
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise SpecError("spec: expected a mapping at the top level")
    data = apply_overrides(data, list(overrides or []))
    try:
        spec = RunSpec.model_validate(data)
    except ValidationError as err:
        raise SpecError(_first_error_line(err)) from None
    try:
        spec.model.resolved_v_lumen()
    except ValueError as err:
        raise SpecError(f"model.n_cells: {err}") from None
    return spec


def read_yaml(path: str | Path, what: str = "spec") -> Any:
    """Parsed YAML of ``path``; SpecError (one line) if it is missing or unreadable."""
    path = Path(path)
    if not path.is_file():
        raise SpecError(f"{path}: no such {what} file")
    try:
        return yaml.safe_load(path.read_text())
    except (yaml.YAMLError, UnicodeDecodeError) as err:
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise SpecError(f"{path}: unreadable YAML ({first})") from None


def load_spec(path: str | Path, overrides: list[str] | None = None) -> RunSpec:
    """Read a YAML run spec; raise SpecError (one line) if missing, unreadable or invalid."""
    return spec_from_dict(read_yaml(path), overrides)


def run_id(spec: RunSpec) -> str:
    """Content id of a run: the first 16 hex digits of sha256 of the resolved spec JSON."""
    import hashlib

    return hashlib.sha256(spec.to_json().encode()).hexdigest()[:16]


# ----------------------------------------------------------------------------- sweeps


class Range(_Strict):
    """An axis given as start, stop (inclusive, to 1e-9 of a step) and step."""

    start: float
    stop: float
    step: float = Field(gt=0.0)

    def values(self) -> list[float]:
        n = int(math.floor((self.stop - self.start) / self.step + 1e-9)) + 1
        if n < 1:
            raise ValueError(f"empty range {self.start:g}..{self.stop:g}")
        return [round(self.start + i * self.step, 10) for i in range(n)]


class Override(_Strict):
    """Conditional override: ``set`` applies to every run whose resolved spec satisfies ``when``."""

    when: str
    set: dict[str, Any]


class Refine(_Strict):
    """Boundary refinement (organoid_cli.refine): bisect the grid of two range axes where
    the morphology labels of neighbouring points differ, down to ``resolution``."""

    axes: tuple[str, str] = Field(("model.alpha", "model.beta"),
                                  description="the two refined axes: range axes of the sweep")
    resolution: float | dict[str, float] = Field(
        description="finest spacing, one for both axes or one per axis; each axis step must be a power of "
                    "two times it, the same power for both")
    thresholds: dict[str, float] = Field(default_factory=dict,
                                         description="classification threshold overrides for the labels")


class SweepSpec(_Strict):
    """A campaign: a base run spec, axes over any run-spec field, replicas, constraints."""

    name: str = Field("sweep", description="free label")
    base: str | dict = Field(default_factory=dict, description="run spec: a path (relative to the sweep file) or a mapping")
    set: dict[str, Any] = Field(default_factory=dict, description="dotted overrides applied to the base")
    axes: dict[str, list[Any] | Range] = Field(default_factory=dict, description="dotted field (or \"f1, f2\" zipped) -> values")
    replicas: int = Field(1, ge=1, description="runs per grid point, each with its own seed")
    sweep_seed: int = Field(0, ge=0, description="seed from which the replica seeds are derived")
    constraints: list[str] = Field(default_factory=list, description="expressions every run must satisfy")
    overrides: list[Override] = Field(default_factory=list, description="conditional overrides, in order")
    refine: Optional[Refine] = Field(None, description="add points between neighbours whose labels differ")

    @model_validator(mode="after")
    def _refine_axes(self) -> "SweepSpec":
        if self.refine is None:
            return self
        a, b = self.refine.axes
        if a == b:
            raise ValueError("refine.axes: two different axes")
        levels = []
        for name in (a, b):
            axis = self.axes.get(name)
            if not isinstance(axis, Range):
                raise ValueError(f"refine.axes: {name} must be an axis given as {{start, stop, step}}")
            res = self.refine.resolution
            res = res.get(name) if isinstance(res, dict) else res
            if res is None or res <= 0:
                raise ValueError(f"refine.resolution: no positive resolution for {name}")
            from .refine import levels_for

            levels.append(levels_for(axis.step, res, name))
        if levels[0] != levels[1]:
            raise ValueError(f"refine.resolution: {a} needs {levels[0]} halvings, {b} {levels[1]}; "
                             f"make them equal")
        return self

    def refine_grid(self):
        """The :class:`organoid_cli.refine.RefineGrid` of ``refine`` (None without it)."""
        if self.refine is None:
            return None
        from .refine import RefineGrid, levels_for

        a, b = self.refine.axes
        ra, rb = self.axes[a], self.axes[b]
        res = self.refine.resolution
        res_a = res[a] if isinstance(res, dict) else res
        return RefineGrid(fields=(a, b), start=(ra.start, rb.start), step=(ra.step, rb.step),
                          n=(len(ra.values()), len(rb.values())), levels=levels_for(ra.step, res_a, a))


@dataclass(frozen=True)
class SweepRun:
    """One expanded run of a sweep."""

    index: int  # position in the deterministic expansion order
    run_id: str
    point: dict  # axis -> value
    replica: int
    seed: int
    spec: "RunSpec"


def _deep_merge(under: dict, over: dict) -> dict:
    """``over`` on top of ``under``, recursively (new dict; inputs untouched)."""
    out = dict(under)
    for key, value in over.items():
        out[key] = _deep_merge(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) else value
    return out


def replica_seed(sweep_seed: int, replica: int) -> int:
    """Seed of replica r: the first 8 bytes of sha256("sweep_seed:r"), below 2^63."""
    import hashlib

    digest = hashlib.sha256(f"{sweep_seed}:{replica}".encode()).digest()
    return int.from_bytes(digest[:8], "big") >> 1


def load_sweep(path: str | Path) -> tuple[SweepSpec, Path]:
    """Read a YAML sweep spec; returns (spec, directory it lives in).  SpecError on bad input."""
    path = Path(path)
    data = read_yaml(path, "sweep")
    if not isinstance(data, dict):
        raise SpecError(f"{path}: expected a mapping at the top level")
    try:
        return SweepSpec.model_validate(data), path.parent
    except ValidationError as err:
        raise SpecError(_first_error_line(err)) from None


def _axis(key: str, vals: list[Any] | Range) -> tuple[tuple[str, ...], list[tuple]]:
    """One axis as (fields, list of value tuples).  ``"a.x, a.y": [[1, 2], [3, 4]]`` is a
    zipped axis: its fields vary together, one tuple per grid value."""
    fields = tuple(f.strip() for f in key.split(","))
    if not all(fields):
        raise SpecError(f"axes.{key}: empty field name")
    try:
        values = vals.values() if isinstance(vals, Range) else list(vals)
    except ValueError as err:
        raise SpecError(f"axes.{key}: {err}") from None
    if not values:
        raise SpecError(f"axes.{key}: no values")
    if len(fields) == 1:
        return fields, [(v,) for v in values]
    if isinstance(vals, Range):
        raise SpecError(f"axes.{key}: a zipped axis needs a list of {len(fields)}-value lists, not a range")
    for v in values:
        if not isinstance(v, (list, tuple)) or len(v) != len(fields):
            raise SpecError(f"axes.{key}: every value must be a list of {len(fields)} values, got {v!r}")
    return fields, [tuple(v) for v in values]


def expand_sweep(sweep: SweepSpec, base_dir: str | Path = ".") -> list[SweepRun]:
    """All runs of a sweep, in a deterministic order (axes in the order given, the last
    varying fastest; replicas innermost).  Every run's seed is
    ``replica_seed(sweep_seed, replica)`` (unless an axis sets ``seed``), so adding
    replicas keeps the existing ones.  Conditional overrides apply in order to the
    spec with defaults filled in; then the spec is validated.  Runs failing a constraint
    are left out (constraints see the resolved spec and ``replica``).  Each
    run's id is the hash of its resolved spec, so a rerun finds its file.  Raises
    SpecError (one line naming the axis or field) when a run's spec is invalid."""
    import itertools

    axes = [(fields, values) for fields, values in (_axis(k, v) for k, v in sweep.axes.items())]
    combos = itertools.product(*[v for _, v in axes]) if axes else [()]
    points = [{f: v for (fields, _), values in zip(axes, combo) for f, v in zip(fields, values)} for combo in combos]
    return expand_points(sweep, base_dir, points)


def expand_points(sweep: SweepSpec, base_dir: str | Path, points: list[dict], first_index: int = 0,
                  known_ids: frozenset[str] = frozenset()) -> list[SweepRun]:
    """The runs of the given grid points (field -> value), replicas innermost, indexed
    from ``first_index``; the rules of :func:`expand_sweep`.  ``known_ids``: run ids that
    already exist elsewhere in the sweep (a repeat is an error)."""
    import copy

    from .expressions import Expression, ExpressionError

    if isinstance(sweep.base, str):
        base_path = Path(base_dir) / sweep.base
        try:
            base = read_yaml(base_path, "run spec") or {}
        except SpecError as err:
            raise SpecError(f"base: {err}") from None
    else:
        base = copy.deepcopy(sweep.base)
    base = apply_overrides(base, [f"{k}={json.dumps(v)}" for k, v in sweep.set.items()])
    try:
        constraints = [Expression(c) for c in sweep.constraints]
    except ExpressionError as err:
        raise SpecError(f"constraints: {err}") from None
    try:
        whens = [(Expression(o.when), o.set) for o in sweep.overrides]
    except ExpressionError as err:
        raise SpecError(f"overrides: {err}") from None
    defaults = RunSpec().model_dump(mode="json")
    runs: list[SweepRun] = []
    for point in points:
        where = ", ".join(f"{k}={v}" for k, v in point.items()) or "base"
        for r in range(sweep.replicas):
            data = apply_overrides(copy.deepcopy(base), [f"{k}={json.dumps(v)}" for k, v in point.items()])
            if "seed" not in point:
                data["seed"] = replica_seed(sweep.sweep_seed, r)
            for when, changes in whens:  # conditions see the spec with defaults filled in
                try:
                    hit = when.evaluate(_deep_merge(defaults, data))
                except ExpressionError as err:
                    raise SpecError(f"overrides: {err}") from None
                if hit:
                    data = apply_overrides(data, [f"{k}={json.dumps(v)}" for k, v in changes.items()])
            try:
                spec = spec_from_dict(data)
            except SpecError as err:
                raise SpecError(f"axes ({where}): {err}") from None
            try:
                if not all(c.evaluate({**spec.resolved(), "replica": r}) for c in constraints):
                    continue
            except ExpressionError as err:
                raise SpecError(f"constraints: {err}") from None
            runs.append(SweepRun(index=first_index + len(runs), run_id=run_id(spec), point=point, replica=r,
                                 seed=spec.seed, spec=spec))
    ids = [run.run_id for run in runs]
    if len(set(ids)) != len(ids) or known_ids.intersection(ids):
        raise SpecError("axes: two runs of the sweep resolve to the same spec (repeated axis values?)")
    return runs


def parse_shard(text: str) -> tuple[int, int]:
    """'I/N' with 1 <= I <= N -> (I, N); SpecError otherwise."""
    try:
        i, n = (int(x) for x in text.split("/"))
    except ValueError:
        raise SpecError(f"--shard {text!r}: expected I/N, e.g. 3/8") from None
    if not 1 <= i <= n:
        raise SpecError(f"--shard {text!r}: need 1 <= I <= N")
    return i, n


def shard(runs: list[SweepRun], i: int, n: int) -> list[SweepRun]:
    """The I-th of N disjoint parts (round-robin over the expansion order, so each part
    samples the whole grid and costs about the same)."""
    return [run for run in runs if run.index % n == i - 1]
