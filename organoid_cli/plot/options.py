"""The ``--set key=value`` options of every figure kind: one parser for all of them.

A kind builds ``Options(kind, options, allowed)`` (unknown keys are refused with the
list of allowed ones) and reads each value with a typed getter, which parses the text
of ``--set`` (or a value given from Python) and words the error.  A value of None is
absent: the getter returns its default.  Kinds with modes use :func:`moded`, which also
refuses the options the chosen mode does not use.  Every error is a :class:`PlotError`
of one line that starts with the kind (``"kind mode=M"`` for a kind with modes).
"""
from __future__ import annotations

from pathlib import Path
from typing import Iterable

import numpy as np

from .data import PlotError, switch_value
from .style import check_output

#: words of an optional number that mean "not given" (e.g. ``--set elev=auto``)
AUTO_WORDS = ("", "auto", "none")


def refuse_unknown(what: str, given: Iterable[str], allowed: Iterable[str]) -> None:
    """PlotError naming the keys of ``given`` not in ``allowed``, and the allowed ones."""
    allowed = sorted(set(allowed))
    unknown = [key for key in given if key not in allowed]
    if unknown:
        names = ", ".join(f"'{key}'" for key in unknown)
        raise PlotError(f"{what}: unknown option{'s' if len(unknown) > 1 else ''} {names}; "
                        f"allowed: {', '.join(allowed)}")


class Options:
    """The ``--set`` options of one kind: unknown keys refused, values parsed here."""

    def __init__(self, kind: str, options: dict | None, allowed: Iterable[str]):
        self.kind = kind
        self.values = dict(options or {})
        self.allowed = sorted(set(allowed))
        refuse_unknown(kind, self.values, self.allowed)

    def has(self, key: str) -> bool:
        return self.values.get(key) is not None

    def float(self, key: str, default: float | None = None, minimum: float | None = None,
              auto: bool = False) -> float | None:
        """A finite number (>= ``minimum`` if given); with ``auto``, one of AUTO_WORDS
        also means the default."""
        value = self.values.get(key)
        if value is None or (auto and str(value).strip().lower() in AUTO_WORDS):
            return default
        try:
            out = float(str(value).strip()) if not isinstance(value, (int, float)) else float(value)
        except ValueError:
            raise PlotError(f"{self.kind}: option {key}={value!r} is not a number") from None
        if not np.isfinite(out):
            raise PlotError(f"{self.kind}: option {key}={value!r} is not a finite number")
        if minimum is not None and out < minimum:
            raise PlotError(f"{self.kind}: option {key}={value!r} must be >= {minimum:g}")
        return out

    def int(self, key: str, default: int | None = None, minimum: int = 1) -> int | None:
        value = self.float(key, None)
        if value is None:
            return default
        if value != int(value) or value < minimum:
            raise PlotError(f"{self.kind}: option {key}={self.values[key]!r} must be an integer >= {minimum}")
        return int(value)

    def bool(self, key: str, default: bool) -> bool:
        value = self.values.get(key)
        if value is None:
            return default
        flag = switch_value(value)
        if flag is None:
            raise PlotError(f"{self.kind}: option {key}={value!r} must be true or false")
        return flag

    def str(self, key: str, default: str | None = None, choices: Iterable[str] | None = None) -> str | None:
        """The text of the option; with ``choices``, one of them (matched in any case)."""
        value = self.values.get(key)
        if value is None:
            return default
        text = str(value).strip()
        if choices is not None:
            choices = list(choices)
            folded = {c.lower(): c for c in choices}
            if text.lower() not in folded:
                raise PlotError(f"{self.kind}: option {key}={value!r}; choose one of {', '.join(choices)}")
            text = folded[text.lower()]
        return text

    def text(self, key: str, default: str | None = None) -> str | None:
        """Like :meth:`str`, but an empty value is refused."""
        text = self.str(key, None)
        if text is None:
            return default
        if not text:
            raise PlotError(f"{self.kind}: option {key}: empty value")
        return text

    def title(self, key: str = "title", default: bool | str = True) -> bool | str:
        """on / off (True / False), or any other text: the title itself."""
        value = self.values.get(key)
        if value is None:
            return default
        flag = switch_value(value)
        return str(value).strip() if flag is None else flag

    def points(self, key: str) -> list[tuple[float, float]]:
        """``"a1,b1;a2,b2"`` (or a list of pairs) -> [(a1, b1), (a2, b2)]."""
        value = self.values.get(key)
        if value is None or value == "":
            return []
        if isinstance(value, str):
            items = [p for p in value.replace(" ", "").split(";") if p]
            pairs = [p.split(",") for p in items]
        else:
            pairs = list(value)
        out = []
        for pair in pairs:
            try:
                a, b = (float(x) for x in pair)
            except (TypeError, ValueError):
                raise PlotError(f"{self.kind}: option {key}={value!r}: expected 'alpha,beta;alpha,beta;...'") from None
            out.append((a, b))
        return out


def moded(kind: str, options: dict | None, modes: dict[str, Iterable[str]], default: str, out: Path):
    """(options, mode, "kind mode=M" for messages, checked output) of a kind with modes:
    the ``mode`` option chooses one of ``modes`` (mode -> the options it uses), and the
    options it does not use are refused."""
    opts = Options(kind, options, {"mode", *{k for v in modes.values() for k in v}})
    mode = opts.str("mode", default, choices=list(modes))
    what = f"{kind} mode={mode}"
    refuse_unknown(what, options or {}, {"mode", *modes[mode]})
    return opts, mode, what, check_output(out)
