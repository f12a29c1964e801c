"""Safe arithmetic / comparison expressions over run-spec fields (sweep constraints).

An expression such as ``model.alpha + model.beta <= 2.6`` or
``activity.k_t1 == 0 and model.n_cells >= 100`` is parsed with :mod:`ast` and only a
whitelist of nodes is accepted: numbers, booleans, strings, dotted field names,
+ - * / // % **, unary -, comparisons, ``and`` / ``or`` / ``not``, ``abs``, ``min``,
``max``.  Nothing is ever passed to ``eval``.

The evaluation is bounded: an expression is at most :data:`MAX_LENGTH` characters,
arithmetic takes numbers only (strings are for comparisons), an integer result may have
at most :data:`MAX_INT_BITS` bits (checked before a power is computed, so
``9**9**9**9`` is refused at once instead of running for ever), and every arithmetic
failure (division by zero, overflow, a type mismatch) is an :class:`ExpressionError`.
"""
from __future__ import annotations

import ast
import operator
from typing import Any, Mapping

_BINOPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv,
           ast.FloorDiv: operator.floordiv, ast.Mod: operator.mod, ast.Pow: operator.pow}
_CMPOPS = {ast.Eq: operator.eq, ast.NotEq: operator.ne, ast.Lt: operator.lt, ast.LtE: operator.le,
           ast.Gt: operator.gt, ast.GtE: operator.ge}
_FUNCS = {"abs": abs, "min": min, "max": max}

#: Longest expression text (a real constraint is one line).
MAX_LENGTH = 1000
#: Largest integer an expression may compute, in bits (floats overflow to an error anyway).
MAX_INT_BITS = 1024


class ExpressionError(ValueError):
    """An expression that is not allowed or names an unknown field."""


def _dotted(node: ast.AST) -> str | None:
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        base = _dotted(node.value)
        return None if base is None else f"{base}.{node.attr}"
    return None


def lookup(data: Mapping[str, Any], dotted: str) -> Any:
    """Value of ``a.b.c`` in nested mappings; KeyError naming the path if absent."""
    node: Any = data
    for part in dotted.split("."):
        if not isinstance(node, Mapping) or part not in node:
            raise KeyError(dotted)
        node = node[part]
    return node


class Expression:
    """A parsed, checked expression; call :meth:`evaluate` with a nested spec dict."""

    def __init__(self, text: str):
        self.text = text
        if not isinstance(text, str):
            raise ExpressionError(f"{text!r}: expected the expression as text")
        if len(text) > MAX_LENGTH:
            raise ExpressionError(f"{text[:40]!r}...: longer than {MAX_LENGTH} characters")
        try:
            self.tree = ast.parse(text, mode="eval").body
        except SyntaxError as err:
            raise ExpressionError(f"{text!r}: not an expression ({err.msg})") from None
        except (RecursionError, MemoryError, ValueError):
            raise ExpressionError(f"{text!r}: nested too deeply") from None
        self.fields: set[str] = set()
        try:
            self._check(self.tree)
        except RecursionError:
            raise ExpressionError(f"{text[:40]!r}: nested too deeply") from None

    def _check(self, node: ast.AST) -> None:
        name = _dotted(node)
        if name is not None:
            if name in _FUNCS:
                raise ExpressionError(f"{self.text!r}: {name} is a function")
            self.fields.add(name)
            return
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float, bool, str)):
            return
        if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
            self._check(node.left)
            self._check(node.right)
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd, ast.Not)):
            self._check(node.operand)
        elif isinstance(node, ast.BoolOp):
            for v in node.values:
                self._check(v)
        elif isinstance(node, ast.Compare) and all(type(op) in _CMPOPS for op in node.ops):
            self._check(node.left)
            for c in node.comparators:
                self._check(c)
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in _FUNCS
              and not node.keywords):
            for a in node.args:
                self._check(a)
        else:
            raise ExpressionError(f"{self.text!r}: {type(node).__name__} is not allowed")

    def evaluate(self, data: Mapping[str, Any]) -> Any:
        """The value of the expression over the nested spec dict ``data``; ExpressionError
        (one line) for an unknown field or an arithmetic error."""
        try:
            return self._eval(self.tree, data)
        except ExpressionError:
            raise
        except ZeroDivisionError:
            raise ExpressionError(f"{self.text!r}: division by zero") from None
        except OverflowError:
            raise ExpressionError(f"{self.text!r}: a number too large (overflow)") from None
        except (ArithmeticError, TypeError, ValueError, RecursionError) as err:
            raise ExpressionError(f"{self.text!r}: cannot evaluate ({' '.join(str(err).split())[:100]})") from None

    def _arith(self, op: ast.operator, left: Any, right: Any) -> Any:
        """One binary operation on numbers, refusing integer results above MAX_INT_BITS."""
        for v in (left, right):
            if not isinstance(v, (int, float)):
                raise ExpressionError(f"{self.text!r}: arithmetic on {type(v).__name__} {v!r}; only numbers")
        if isinstance(op, ast.Pow) and isinstance(left, int) and isinstance(right, int) and right > 0:
            bits = max(1, abs(left).bit_length() - 1) * right if abs(left) > 1 else 0
            if bits > MAX_INT_BITS:
                raise ExpressionError(f"{self.text!r}: {left}**{right} is too large (more than {MAX_INT_BITS} bits)")
        if isinstance(op, ast.Pow) and isinstance(right, int) and abs(right) > 10**6 and abs(left) not in (0, 1):
            raise ExpressionError(f"{self.text!r}: exponent {right} is too large")
        value = _BINOPS[type(op)](left, right)
        if isinstance(value, complex):
            raise ExpressionError(f"{self.text!r}: {left}**{right} is not a real number")
        if isinstance(value, int) and value.bit_length() > MAX_INT_BITS:
            raise ExpressionError(f"{self.text!r}: an integer of more than {MAX_INT_BITS} bits")
        return value

    def _eval(self, node: ast.AST, data: Mapping[str, Any]) -> Any:
        name = _dotted(node)
        if name is not None:
            try:
                return lookup(data, name)
            except KeyError:
                raise ExpressionError(f"{self.text!r}: unknown field {name}") from None
        if isinstance(node, ast.Constant):
            return node.value
        if isinstance(node, ast.BinOp):
            return self._arith(node.op, self._eval(node.left, data), self._eval(node.right, data))
        if isinstance(node, ast.UnaryOp):
            v = self._eval(node.operand, data)
            if isinstance(node.op, ast.Not):
                return not v
            if not isinstance(v, (int, float)):
                raise ExpressionError(f"{self.text!r}: sign of {type(v).__name__} {v!r}; only numbers")
            return -v if isinstance(node.op, ast.USub) else +v
        if isinstance(node, ast.BoolOp):
            values = (self._eval(v, data) for v in node.values)
            return all(values) if isinstance(node.op, ast.And) else any(values)
        if isinstance(node, ast.Compare):
            left = self._eval(node.left, data)
            for op, comp in zip(node.ops, node.comparators):
                right = self._eval(comp, data)
                if not _CMPOPS[type(op)](left, right):
                    return False
                left = right
            return True
        if isinstance(node, ast.Call):
            return _FUNCS[node.func.id](*(self._eval(a, data) for a in node.args))
        raise ExpressionError(f"{self.text!r}: cannot evaluate")  # unreachable after _check
