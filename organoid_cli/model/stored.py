"""The spec and rules a run file says its run was made with, checked against this
version's schema before anything uses them.

The run-file reader (:mod:`organoid_cli.store`, ``read_run`` / ``read_summary``) calls
:func:`stored_spec_problem` and :func:`stored_rules_problem` on the decoded root
attributes of every file it opens; a file with a problem is one "damaged run file (why)"
line, so that no consumer (catalog, status, analyze, classify, plot, export, report) meets
a section that is a list, a number that is a string, or no model at all.

Files of other versions stay readable: a field that a file lacks (it predates the field;
every new field's default keeps the old behaviour) and a key this version does not know
are let through.  A field that is there must be a value its section accepts, and the
fields that consumers read without a default (REQUIRED) must be there.
"""
from __future__ import annotations

import math
from typing import Any

#: Fields read without a default by the consumers of a run file (the energy of the final
#: shape, the classification, the cost calibration); every version has written them.
REQUIRED = {"model": ("n_cells", "alpha", "beta", "v_lumen", "k_cell", "k_lumen", "v0_cell"),
            "activity": ("k_t1",)}


def _first_error(err) -> str:
    """'field: message' of the first error of a pydantic ValidationError."""
    first = err.errors()[0]
    where = ".".join(str(p) for p in first.get("loc", ()))
    return f"{where}: {first.get('msg', 'invalid')}" if where else str(first.get("msg", "invalid"))


def stored_spec_problem(spec: dict[str, Any]) -> str | None:
    """Why ``spec`` (the decoded /spec attribute of a run file) cannot be the resolved spec
    of a run, in a few words naming the field; None when it can.

    Every section of :class:`~organoid_cli.model.spec.RunSpec` that the spec holds must be
    a mapping whose known fields validate as that section (its own types, bounds and
    checks; fields it lacks take their defaults, unknown keys are ignored); the REQUIRED
    sections and fields must be there; ``name`` must be text and ``seed`` an integer."""
    from pydantic import BaseModel, ValidationError

    from .spec import RunSpec

    if not isinstance(spec.get("name", ""), str):
        return "spec name is not text"
    seed = spec.get("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        return "spec seed is not a non-negative integer"
    for key, field in RunSpec.model_fields.items():
        section = field.annotation
        if key == "limits" or not (isinstance(section, type) and issubclass(section, BaseModel)):
            continue  # limits are never stored; name and seed: above
        if key not in spec:
            if key in REQUIRED:
                return f"spec has no {key} section"
            continue
        value = spec[key]
        if not isinstance(value, dict):
            return f"spec {key} is a {type(value).__name__}, not a mapping"
        missing = [name for name in REQUIRED.get(key, ()) if name not in value]
        if missing:
            return f"spec {key} has no {', '.join(missing)}"
        try:
            section.model_validate({k: v for k, v in value.items() if k in section.model_fields})
        except ValidationError as err:
            return f"spec {key}.{_first_error(err)}"
        except (ValueError, TypeError, ArithmeticError) as err:  # a section check on odd values
            return f"spec {key}: {' '.join(str(err).split())[:200]}"
    return None


def stored_rules_problem(rules: dict[str, Any]) -> str | None:
    """Why ``rules`` (the decoded /rules attribute) is not what a run writes, or None: the
    time step in force, ``dt_used``, must be a positive finite number (written as text)."""
    if "dt_used" not in rules:
        return None  # a file from before the retries
    try:
        dt = float(rules["dt_used"])
    except (TypeError, ValueError):
        return "rules dt_used is not a number"
    if isinstance(rules["dt_used"], bool) or not math.isfinite(dt) or dt <= 0:
        return "rules dt_used is not a positive finite number"
    return None
