"""Sweep specifications: a base run spec plus axes, replicas, constraints and conditional
overrides (pydantic models, YAML loading), their deterministic expansion into runs
(seeds, run ids) and shards for job arrays.

The run spec itself (fields, validation, ``--set``, run ids) is :mod:`organoid_cli.model.spec`;
running the expanded runs is :mod:`organoid_cli.campaign.sweep`.
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional

from pydantic import Field, ValidationError, field_validator, model_validator

from ..model.spec import (MAX_SEED, RunSpec, SpecError, StrictModel, deep_merge, first_error_line, moved_preset,
                          parse_value, read_yaml, run_id, set_dotted, spec_from_dict)


class Range(StrictModel):
    """An axis given as start, stop (inclusive, to 1e-9 of a step) and step."""

    start: float
    stop: float
    step: float = Field(gt=0.0)

    def count(self) -> int:
        """Number of values, without making them (0 for an empty range)."""
        return max(0, int(math.floor((self.stop - self.start) / self.step + 1e-9)) + 1)

    def values(self) -> list[float]:
        n = self.count()
        if n < 1:
            raise ValueError(f"empty range {self.start:g}..{self.stop:g}")
        return [round(self.start + i * self.step, 10) for i in range(n)]


class Override(StrictModel):
    """Conditional override: ``set`` applies to every run whose resolved spec satisfies ``when``."""

    when: str
    set: dict[str, Any]


class Refine(StrictModel):
    """Boundary refinement (organoid_cli.campaign.refine): bisect the grid of two range axes where
    the morphology labels of neighbouring points differ, down to ``resolution``."""

    axes: tuple[str, str] = Field(("model.alpha", "model.beta"),
                                  description="the two refined axes: range axes of the sweep")
    resolution: float | dict[str, float] = Field(
        description="finest spacing, one for both axes or one per axis; each axis step must be a power of "
                    "two times it, the same power for both")
    thresholds: dict[str, float] = Field(default_factory=dict,
                                         description="classification threshold overrides for the labels")


class SweepLimits(StrictModel):
    """What one sweep may expand to at most; raise in the sweep file (``limits: {max_runs:
    200000}``) to allow more.  The runs' own limits are the run spec's ``limits``."""

    max_runs: int = Field(50_000, ge=1, description="most runs of the expansion (grid points x replicas), "
                                                    "counted before anything is expanded")
    max_refine_levels: int = Field(10, ge=0, description="most halvings of a refined sweep's steps")


def axis_length(vals: Any) -> int:
    """Number of values of one axis (a list or a Range), without expanding a range."""
    return vals.count() if isinstance(vals, Range) else len(vals)


class SweepSpec(StrictModel):
    """A campaign: a base run spec, axes over any run-spec field, replicas, constraints."""

    name: str = Field("sweep", description="free label")
    base: str | dict = Field(default_factory=dict, description="run spec: a path (relative to the sweep file) or a mapping")
    set: dict[str, Any] = Field(default_factory=dict, description="dotted overrides applied to the base")
    axes: dict[str, list[Any] | Range] = Field(default_factory=dict, description="dotted field (or \"f1, f2\" zipped) -> values")
    replicas: int = Field(1, ge=1, description="runs per grid point, each with its own seed")
    sweep_seed: int = Field(0, ge=0, le=MAX_SEED, description="seed from which the replica seeds are derived")
    constraints: list[str] = Field(default_factory=list, description="expressions every run must satisfy")
    overrides: list[Override] = Field(default_factory=list, description="conditional overrides, in order")
    refine: Optional[Refine] = Field(None, description="add points between neighbours whose labels differ")
    limits: SweepLimits = Field(default_factory=SweepLimits, description="bounds on the size of the sweep")

    @field_validator("axes", mode="before")
    @classmethod
    def _axes_kinds(cls, axes: Any) -> Any:
        """Each axis is a list of values or a {start, stop, step} range: a mapping is checked
        as a range here, so that its error names the range's field (not the list form)."""
        if not isinstance(axes, dict):
            return axes
        out = {}
        for key, vals in axes.items():
            if isinstance(vals, dict):
                try:
                    vals = Range.model_validate(vals)
                except ValidationError as err:
                    raise ValueError(f"axes.{key}.{first_error_line(err, Range)}") from None
            elif not isinstance(vals, (list, tuple, Range)):
                raise ValueError(f"axes.{key}: expected a list of values or {{start, stop, step}}, "
                                 f"got {type(vals).__name__}")
            out[key] = vals
        return out

    @model_validator(mode="after")
    def _size(self) -> "SweepSpec":
        """Count the runs before anything is expanded; refuse above limits.max_runs."""
        n = self.replicas
        for vals in self.axes.values():
            n *= axis_length(vals)
        if n > self.limits.max_runs:
            sizes = " x ".join(f"{axis_length(v):,}" for v in self.axes.values()) or "1"
            raise ValueError(f"axes: {n:,} runs ({sizes} points x {self.replicas:,} replicas) is above "
                             f"limits.max_runs = {self.limits.max_runs:,}; raise limits.max_runs in the sweep "
                             f"file if you mean it")
        return self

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
        if levels[0] > self.limits.max_refine_levels:
            raise ValueError(f"refine.resolution: {levels[0]} halvings is above limits.max_refine_levels = "
                             f"{self.limits.max_refine_levels}; raise it in the sweep file if you mean it")
        if levels[0] != levels[1]:
            raise ValueError(f"refine.resolution: {a} needs {levels[0]} halvings, {b} {levels[1]}; "
                             f"make them equal")
        return self

    def refine_grid(self):
        """The :class:`organoid_cli.campaign.refine.RefineGrid` of ``refine`` (None without it)."""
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


def replica_seed(sweep_seed: int, replica: int) -> int:
    """Seed of replica r: the first 8 bytes of sha256("sweep_seed:r"), below 2^63."""
    import hashlib

    digest = hashlib.sha256(f"{sweep_seed}:{replica}".encode()).digest()
    return int.from_bytes(digest[:8], "big") >> 1


def load_sweep(path: str | Path, overrides: list[str] | None = None,
               replicas: int | None = None) -> tuple[SweepSpec, Path]:
    """Read a YAML sweep spec; returns (spec, directory it lives in).  SpecError on bad input,
    and for a run spec given as a sweep (naming ``organoid run``).

    ``overrides`` (``dotted.key=value``, the values parsed as ``--set`` values) are added to
    the sweep's ``set:``, the overrides of its base run spec, so every run and its run id
    change with them; a key that is an axis of the sweep is refused (the axis would win).
    ``replicas`` (``--replicas``) replaces the sweep's replica count: replica r keeps its
    seed and run id whatever the count, so a campaign runs in parts (the first 10
    replicas, later 20: the 10 more) and every part's runs are runs of the full preset."""
    path = moved_preset(path)  # base: paths are relative to where the file really is
    data = read_yaml(path, "sweep")
    if not isinstance(data, dict):
        raise SpecError(f"{path}: expected a mapping at the top level")
    run_only = [k for k in data if k in RunSpec.model_fields and k not in SweepSpec.model_fields]
    if run_only and "base" not in data:
        raise SpecError(f"{path}: this is a run spec (it has '{run_only[0]}:'), not a sweep spec; "
                        f"run it with: organoid run {path} -o OUT.h5")
    try:
        sweep = SweepSpec.model_validate(data)
    except ValidationError as err:
        raise SpecError(first_error_line(err, SweepSpec)) from None
    if overrides:
        sweep = sweep.model_copy(update={"set": {**sweep.set, **parse_overrides(sweep, overrides)}})
    if replicas is not None:
        try:
            sweep = SweepSpec.model_validate({**sweep.model_dump(exclude_unset=True), "replicas": replicas})
        except ValidationError as err:
            raise SpecError(f"--replicas {replicas}: {first_error_line(err, SweepSpec)}") from None
    return sweep, path.parent


def parse_overrides(sweep: SweepSpec, overrides: list[str]) -> dict[str, Any]:
    """``--set dotted.key=value`` items of a sweep as a dict for its ``set:``; SpecError for an
    item without ``=``, an empty key, or a key one of the sweep's axes varies."""
    axis_fields = {f.strip() for key in sweep.axes for f in key.split(",")}
    out: dict[str, Any] = {}
    for item in overrides:
        key, eq, value = item.partition("=")
        key = key.strip()
        if not eq or not all(key.split(".")):
            raise SpecError(f"--set {item!r}: expected dotted.key=value")
        if key in axis_fields:
            raise SpecError(f"--set {key}: is an axis of this sweep; change the axis in the sweep file")
        out[key] = parse_value(value, f"--set {key}")
    return out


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
    from .expressions import Expression, ExpressionError

    if isinstance(sweep.base, str):
        base_path = Path(base_dir) / sweep.base
        try:
            base = read_yaml(base_path, "run spec") or {}
        except SpecError as err:
            raise SpecError(f"base: {err}") from None
    else:
        base = copy.deepcopy(sweep.base)
    if not isinstance(base, dict):
        raise SpecError("base: expected a run spec mapping")
    base = set_all(base, sweep.set)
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
            data = set_all(copy.deepcopy(base), point)
            if "seed" not in point:
                data["seed"] = replica_seed(sweep.sweep_seed, r)
            for when, changes in whens:  # conditions see the spec with defaults filled in
                try:
                    hit = when.evaluate(deep_merge(defaults, data))
                except ExpressionError as err:
                    raise SpecError(f"overrides: {err}") from None
                if hit:
                    data = set_all(data, changes)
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


def set_all(data: dict, values: dict[str, Any]) -> dict:
    """Set every ``dotted.key: value`` of ``values`` in ``data`` (spec.set_dotted, in place)."""
    for key, value in values.items():
        set_dotted(data, key, copy.deepcopy(value))
    return data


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


def axis_fields(sweep: SweepSpec) -> list[str]:
    """The swept run-spec fields, in axis order (zipped axes split into their fields)."""
    return [f.strip() for key in sweep.axes for f in key.split(",")]
