"""The operators of the expression language (:mod:`animkit.channels.expression`): which Python
syntax maps to which operation, and what is refused with which reason."""

from __future__ import annotations

import ast

__all__ = ["BINOPS", "BINOP_SYMBOLS", "COMPARE", "REFUSED"]

BINOPS: dict[type, str] = {
    ast.Add: "add",
    ast.Sub: "sub",
    ast.Mult: "mul",
    ast.Div: "div",
    ast.FloorDiv: "floordiv",
    ast.Mod: "mod",
    ast.Pow: "pow",
}
BINOP_SYMBOLS: dict[type, str] = {
    ast.MatMult: "@",
    ast.BitAnd: "&",
    ast.BitOr: "|",
    ast.BitXor: "^",
    ast.LShift: "<<",
    ast.RShift: ">>",
}
COMPARE: dict[type, str] = {
    ast.Lt: "lt",
    ast.LtE: "le",
    ast.Gt: "gt",
    ast.GtE: "ge",
    ast.Eq: "eq",
    ast.NotEq: "ne",
}
REFUSED: tuple[tuple[tuple[type, ...], str], ...] = (
    ((ast.Attribute,), "attribute access is not allowed"),
    ((ast.Subscript, ast.Slice), "subscripts are not allowed"),
    ((ast.Lambda,), "lambda is not allowed"),
    (
        (ast.ListComp, ast.SetComp, ast.DictComp, ast.GeneratorExp),
        "comprehensions are not allowed",
    ),
    ((ast.JoinedStr, ast.FormattedValue), "f-strings are not allowed"),
    ((ast.NamedExpr,), "assignment expressions (:=) are not allowed"),
    ((ast.Starred,), "starred arguments are not allowed"),
    ((ast.List, ast.Tuple, ast.Set, ast.Dict), "lists, tuples, sets and dicts are not allowed"),
    (
        (ast.IfExp,),
        "conditional expressions (a if c else b) are not allowed; use clip, min, max, "
        "smoothstep or comparisons (1.0 when true, 0.0 when false)",
    ),
    ((ast.BoolOp,), "'and' / 'or' are not allowed; multiply comparisons instead"),
    ((ast.Await, ast.Yield, ast.YieldFrom), "await and yield are not allowed"),
)
