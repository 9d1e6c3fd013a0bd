"""The small tree an expression compiles to: evaluation with numpy and exact derivatives.

Nothing here reads user text. :mod:`animkit.channels.expression` checks the Python syntax
tree of an expression against its whitelist and builds these nodes; the nodes are then
evaluated by the interpreter below (numpy operations on whole arrays of times) and
differentiated symbolically (so derivatives of any order are exact, not finite
differences).

A node is ``Node(op, args, value, name, col)``:

- ``op == "num"``: a number ``value``;
- ``op == "var"``: the time ``t`` or a parameter, ``name``;
- ``op == "dparam"``: the ``value``-th time derivative of the animated parameter ``name``;
- any other ``op`` is an operation of :data:`ARITY` applied to ``args``.

``col`` is the 1-based column in the source the node came from (derivative nodes keep the
column of the node they differentiate), used in error messages.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from typing import TypeAlias

import numpy as np
from numpy.typing import NDArray

FloatArray: TypeAlias = NDArray[np.float64]
Value: TypeAlias = FloatArray | float

__all__ = [
    "ARITY",
    "Node",
    "contains_var",
    "diff",
    "evaluate",
    "locate_non_finite",
    "post_order",
    "share",
]


@dataclass(frozen=True, eq=False)
class Node:
    """One node of a compiled expression (see the module docstring)."""

    op: str
    args: tuple[Node, ...] = ()
    value: float = 0.0
    name: str = ""
    col: int = 0


def _cmp(f: Callable[[Value, Value], object]) -> Callable[[Value, Value], Value]:
    def g(a: Value, b: Value) -> Value:
        return np.asarray(f(a, b), dtype=np.float64)

    return g


def _clip(x: Value, lo: Value, hi: Value) -> Value:
    return np.minimum(np.maximum(x, lo), hi)


def _where(c: Value, a: Value, b: Value) -> Value:
    return np.where(np.asarray(c) != 0.0, a, b)


#: The numpy implementation of every operation.
IMPL: dict[str, Callable[..., Value]] = {
    "add": np.add,
    "sub": np.subtract,
    "mul": np.multiply,
    "div": np.divide,
    "pow": np.power,
    "neg": np.negative,
    "mod": np.mod,
    "fmod": np.fmod,
    "floordiv": np.floor_divide,
    "lt": _cmp(np.less),
    "le": _cmp(np.less_equal),
    "gt": _cmp(np.greater),
    "ge": _cmp(np.greater_equal),
    "eq": _cmp(np.equal),
    "ne": _cmp(np.not_equal),
    "sin": np.sin,
    "cos": np.cos,
    "tan": np.tan,
    "asin": np.arcsin,
    "acos": np.arccos,
    "atan": np.arctan,
    "atan2": np.arctan2,
    "sinh": np.sinh,
    "cosh": np.cosh,
    "tanh": np.tanh,
    "exp": np.exp,
    "log": np.log,
    "log10": np.log10,
    "sqrt": np.sqrt,
    "abs": np.abs,
    "min": np.minimum,
    "max": np.maximum,
    "clip": _clip,
    "floor": np.floor,
    "ceil": np.ceil,
    "round": np.rint,
    "trunc": np.trunc,
    "sign": np.sign,
    "hypot": np.hypot,
    "where": _where,
}

#: Number of arguments of every operation.
ARITY: dict[str, int] = {
    **dict.fromkeys(
        ("add", "sub", "mul", "div", "pow", "mod", "fmod", "floordiv", "atan2", "hypot"), 2
    ),
    **dict.fromkeys(("lt", "le", "gt", "ge", "eq", "ne", "min", "max"), 2),
    **dict.fromkeys(("clip", "where"), 3),
    **dict.fromkeys(
        (
            "neg",
            "sin",
            "cos",
            "tan",
            "asin",
            "acos",
            "atan",
            "sinh",
            "cosh",
            "tanh",
            "exp",
            "log",
            "log10",
            "sqrt",
            "abs",
            "floor",
            "ceil",
            "round",
            "trunc",
            "sign",
        ),
        1,
    ),
}

#: Operations whose derivative is zero wherever it exists (piecewise constant results).
_FLAT = frozenset(
    ("floordiv", "lt", "le", "gt", "ge", "eq", "ne", "floor", "ceil", "round", "trunc", "sign")
)


# ----------------------------------------------------------------------- evaluation
ParamDerivative: TypeAlias = Callable[[str, int], FloatArray]


def evaluate(node: Node, env: Mapping[str, Value], dparam: ParamDerivative | None = None) -> Value:
    """Evaluate ``node`` with the variables of ``env`` (arrays that broadcast together).

    ``dparam(name, order)`` gives the derivatives of animated parameters (only needed for
    derivative trees). Sub-trees shared by several parents (derivative trees share many)
    are evaluated once. Run under ``np.errstate(all="ignore")``: non-finite values are the
    caller's to detect.
    """
    memo: dict[int, Value] = {}

    def run(n: Node) -> Value:
        op = n.op
        if op == "num":
            return n.value
        if op == "var":
            return env[n.name]
        key = id(n)
        if key in memo:
            return memo[key]
        v: Value
        if op == "dparam":
            if dparam is None:  # pragma: no cover - derivative trees come with dparam
                raise RuntimeError("derivative of a parameter without a parameter source")
            v = dparam(n.name, int(n.value))
        else:
            v = IMPL[op](*[run(a) for a in n.args])
        memo[key] = v
        return v

    return run(node)


def locate_non_finite(
    node: Node, env: Mapping[str, Value], dparam: ParamDerivative | None = None
) -> Node | None:
    """The innermost node whose value is not finite although its arguments are.

    ``env`` holds one sample (0-d values). Returns None when every value is finite. Each
    distinct node is visited once, in :func:`post_order`.
    """
    values: dict[int, Value] = {}
    for n in post_order(node):
        v = IMPL[n.op](*[values[id(a)] for a in n.args]) if n.args else evaluate(n, env, dparam)
        if not np.all(np.isfinite(v)):
            return n
        values[id(n)] = v
    return None


def post_order(node: Node) -> Iterator[Node]:
    """Each distinct node of ``node`` once, after its arguments (left to right), ``node``
    last; without recursion (derivative trees share sub-trees: walking every path would
    cost exponentially in the derivative's order)."""
    seen: set[int] = set()
    todo: list[tuple[Node, bool]] = [(node, False)]
    while todo:
        n, ready = todo.pop()
        if id(n) in seen:
            continue
        if ready or not n.args:
            seen.add(id(n))
            yield n
            continue
        todo.append((n, True))
        todo.extend((a, False) for a in reversed(n.args) if id(a) not in seen)


def contains_var(node: Node) -> bool:
    """True when ``node`` depends on ``t``, a parameter or a parameter derivative."""
    if node.op in ("var", "dparam"):
        return True
    return any(contains_var(a) for a in node.args)


def share(node: Node) -> Node:
    """The same tree with structurally equal sub-trees merged into one node.

    Derivative trees repeat sub-expressions (``cos(a)`` in several terms); merged, each is
    evaluated once by :func:`evaluate`. Columns of merged nodes are those met first.
    """
    table: dict[tuple[object, ...], Node] = {}
    done: dict[int, Node] = {}  # each distinct node is walked once

    def walk(n: Node) -> Node:
        if id(n) in done:
            return done[id(n)]
        args = tuple(walk(a) for a in n.args)
        key = (n.op, n.value, n.name, tuple(id(a) for a in args))
        if key not in table:
            same = all(a is b for a, b in zip(args, n.args, strict=True))
            table[key] = n if same else Node(n.op, args, n.value, n.name, n.col)
        done[id(n)] = table[key]
        return table[key]

    return walk(node)


# ------------------------------------------------------------------- construction
def num(v: float, col: int = 0) -> Node:
    """A number node."""
    return Node("num", value=float(v), col=col)


def _is(n: Node, v: float) -> bool:
    return n.op == "num" and n.value == v


def _fold(op: str, args: tuple[Node, ...], col: int) -> Node | None:
    """Fold an operation of numbers into a number when the result is finite."""
    if all(a.op == "num" for a in args):
        with np.errstate(all="ignore"):
            v = float(IMPL[op](*[a.value for a in args]))
        if math.isfinite(v):
            return num(v, col)
    return None


# Simplifications of the binary operations, tried in order: (operand "a" or "b", the number
# it equals, the result: the operand "a" or "b", "-b", or a number).
_SIMPLIFY: dict[str, tuple[tuple[str, float, str | float], ...]] = {
    "add": (("a", 0.0, "b"), ("b", 0.0, "a")),
    "sub": (("b", 0.0, "a"), ("a", 0.0, "-b")),
    "mul": (("a", 0.0, 0.0), ("b", 0.0, 0.0), ("a", 1.0, "b"), ("b", 1.0, "a")),
    "div": (("a", 0.0, 0.0), ("b", 1.0, "a")),
    "pow": (("b", 0.0, 1.0), ("b", 1.0, "a")),
}


def make(op: str, *args: Node, col: int = 0) -> Node:
    """An operation node, with the obvious simplifications (x + 0, x * 1, x * 0, ...)."""
    rules = _SIMPLIFY.get(op)
    if rules is not None:
        a, b = args
        for side, value, result in rules:
            if not _is(a if side == "a" else b, value):
                continue
            if isinstance(result, float):
                return num(result, col)
            return a if result == "a" else b if result == "b" else make("neg", b, col=col)
    elif op == "neg":
        (a,) = args
        if a.op == "neg":
            return a.args[0]
    elif op == "where":
        _, a, b = args
        if a.op == "num" and b.op == "num" and a.value == b.value:
            return a
    folded = _fold(op, args, col)
    return folded if folded is not None else Node(op, tuple(args), col=col)


# ----------------------------------------------------------------- differentiation
def diff(node: Node, animated: frozenset[str]) -> Node:
    """The exact time derivative of ``node``.

    ``t`` has derivative 1; a parameter has derivative 0 unless its name is in
    ``animated`` (then it becomes a ``dparam`` node). At kinks (``abs`` at 0, ``min`` when
    the arguments tie, ``clip`` at the bounds) the derivative of one side is taken. Each
    distinct node is differentiated once, so a shared sub-tree costs once, not once per
    path to it.
    """
    memo: dict[int, Node] = {}

    def of(n: Node) -> Node:
        key = id(n)
        if key not in memo:
            memo[key] = _diff(n, animated, of)
        return memo[key]

    return of(node)


def size(node: Node) -> tuple[int, int]:
    """(distinct nodes, depth) of ``node``: shared sub-trees counted once; without recursion."""
    depth: dict[int, int] = {}
    for n in post_order(node):
        depth[id(n)] = 1 + max((depth[id(a)] for a in n.args), default=0)
    return len(depth), depth[id(node)]


def _diff(node: Node, animated: frozenset[str], diff_of: Callable[[Node], Node]) -> Node:
    op, c = node.op, node.col
    if op == "num":
        return num(0.0, c)
    if op == "var":
        if node.name == "t":
            return num(1.0, c)
        if node.name in animated:
            return Node("dparam", value=1.0, name=node.name, col=c)
        return num(0.0, c)
    if op == "dparam":
        return Node("dparam", value=node.value + 1.0, name=node.name, col=c)
    if op in _FLAT:
        return num(0.0, c)

    def m(o: str, *a: Node) -> Node:
        return make(o, *a, col=c)

    args = node.args
    d = [diff_of(a) for a in args]
    one = num(1.0, c)
    if op == "add":
        return m("add", d[0], d[1])
    if op == "sub":
        return m("sub", d[0], d[1])
    if op == "neg":
        return m("neg", d[0])
    if op == "mul":
        a, b = args
        return m("add", m("mul", d[0], b), m("mul", a, d[1]))
    if op == "div":
        a, b = args
        return m("sub", m("div", d[0], b), m("div", m("mul", a, d[1]), m("mul", b, b)))
    if op == "pow":
        a, b = args
        if _is(d[1], 0.0):  # constant exponent: b a^(b-1) a'
            return m("mul", m("mul", b, m("pow", a, m("sub", b, one))), d[0])
        return m("mul", node, m("add", m("mul", d[1], m("log", a)), m("div", m("mul", b, d[0]), a)))
    if op in ("mod", "fmod"):
        a, b = args
        whole = m("floor" if op == "mod" else "trunc", m("div", a, b))
        return m("sub", d[0], m("mul", d[1], whole))
    (a, *rest) = args
    da = d[0]
    if op == "sin":
        return m("mul", m("cos", a), da)
    if op == "cos":
        return m("neg", m("mul", m("sin", a), da))
    if op == "tan":
        return m("div", da, m("mul", m("cos", a), m("cos", a)))
    if op in ("asin", "acos"):
        r = m("div", da, m("sqrt", m("sub", one, m("mul", a, a))))
        return r if op == "asin" else m("neg", r)
    if op == "atan":
        return m("div", da, m("add", one, m("mul", a, a)))
    if op == "atan2":  # atan2(y, x)
        y, x = args
        dy, dx = d
        return m(
            "div",
            m("sub", m("mul", x, dy), m("mul", y, dx)),
            m("add", m("mul", x, x), m("mul", y, y)),
        )
    if op == "sinh":
        return m("mul", m("cosh", a), da)
    if op == "cosh":
        return m("mul", m("sinh", a), da)
    if op == "tanh":
        return m("mul", m("sub", one, m("mul", node, node)), da)
    if op == "exp":
        return m("mul", node, da)
    if op == "log":
        return m("div", da, a)
    if op == "log10":
        return m("div", da, m("mul", a, num(math.log(10.0), c)))
    if op == "sqrt":
        return m("div", da, m("mul", num(2.0, c), node))
    if op == "abs":
        return m("mul", m("sign", a), da)
    if op == "hypot":
        b = rest[0]
        return m("div", m("add", m("mul", a, da), m("mul", b, d[1])), node)
    if op == "min":
        return m("where", m("le", a, rest[0]), da, d[1])
    if op == "max":
        return m("where", m("ge", a, rest[0]), da, d[1])
    if op == "clip":
        lo, hi = rest
        return m("where", m("lt", a, lo), d[1], m("where", m("gt", a, hi), d[2], da))
    if op == "where":
        return m("where", a, d[1], d[2])
    raise AssertionError(f"no derivative rule for {op}")  # pragma: no cover
