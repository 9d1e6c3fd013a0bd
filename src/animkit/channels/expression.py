"""Expression channels: ``abs(sin(omega*t + theta0)) * exp(-k*t)`` as a channel of time.

An expression is a one-line formula in Python syntax of the time ``t`` (seconds) and of
named parameters. A parameter is a number or a scalar channel (so parameters can be
animated); the expression is evaluated with numpy over all the times at once and has exact
derivatives of any order (symbolic differentiation).

Safety: the text is never given to ``eval``/``exec``/``compile``-to-code. It is parsed to
Python's syntax tree (:func:`ast.parse`) and every node is checked against a whitelist:
numbers, the names ``t``, the parameters and the constants ``pi``, ``e``, ``tau``, the
operators ``+ - * / // % **``, unary ``-``/``+``, comparisons ``< <= > >= == !=`` (1.0 when
true, 0.0 when false), and calls of the functions in :data:`FUNCTIONS` with positional
arguments. Everything else -- attribute access, subscripts, dunder names, imports, lambdas,
comprehensions, f-strings and other strings, ``:=``, starred or keyword arguments, calls of
anything else -- is refused with an :class:`ExpressionError` that shows the expression and
the column of the offending part. Sizes are bounded: at most :data:`MAX_LENGTH` characters,
:data:`MAX_NODES` syntax nodes and :data:`MAX_DEPTH` levels of nesting; number literals
at most :data:`MAX_CONSTANT` in size; constant exponents at most :data:`MAX_EXPONENT`.
Derivatives go up to order :data:`MAX_ORDER`, at most :data:`MAX_DERIVATIVE_NODES`
distinct operations nested at most :data:`MAX_DERIVATIVE_DEPTH` deep. Evaluation is in
float64 (no Python big integers), and a result that is not finite or larger than
:data:`MAX_RESULT` is refused with an :class:`ExpressionError` naming the time and the
sub-expression where it first went wrong.
"""

from __future__ import annotations

import ast
import functools
import keyword
import math
from collections.abc import Mapping
from typing import NoReturn

import numpy as np
from numpy.typing import ArrayLike

from animkit.channels import _ir
from animkit.channels._ir import Node
from animkit.channels._syntax import BINOP_SYMBOLS, BINOPS, COMPARE, REFUSED
from animkit.channels.protocol import (
    Channel,
    ChannelBase,
    ChannelError,
    ChannelLike,
    FloatArray,
    as_channel,
    channel_shape,
    check_order,
    derivative_of,
)

__all__ = [
    "CONSTANTS",
    "FUNCTIONS",
    "MAX_CONSTANT",
    "MAX_DEPTH",
    "MAX_DERIVATIVE_DEPTH",
    "MAX_DERIVATIVE_NODES",
    "MAX_EXPONENT",
    "MAX_LENGTH",
    "MAX_NODES",
    "MAX_ORDER",
    "MAX_RESULT",
    "Expression",
    "ExpressionError",
    "expression",
]

#: Longest expression accepted, in characters.
MAX_LENGTH = 1000
#: Most nodes of the Python syntax tree.
MAX_NODES = 500
#: Deepest nesting of operations and calls.
MAX_DEPTH = 64
#: Largest number literal (absolute value).
MAX_CONSTANT = 1e12
#: Largest constant exponent of ``**`` (absolute value).
MAX_EXPONENT = 64.0
#: Largest value an expression may produce (absolute value).
MAX_RESULT = 1e15
#: Highest derivative order of an expression.
MAX_ORDER = 16
#: Most distinct operations in a derivative of an expression, and their deepest nesting.
MAX_DERIVATIVE_NODES = 20_000
MAX_DERIVATIVE_DEPTH = 250

#: Named constants.
CONSTANTS: dict[str, float] = {"pi": math.pi, "e": math.e, "tau": math.tau}

#: The callable functions: name -> (fewest, most arguments, description).
FUNCTIONS: dict[str, tuple[int, int, str]] = {
    "sin": (1, 1, "sine (radians)"),
    "cos": (1, 1, "cosine (radians)"),
    "tan": (1, 1, "tangent (radians)"),
    "asin": (1, 1, "arc sine"),
    "acos": (1, 1, "arc cosine"),
    "atan": (1, 1, "arc tangent"),
    "atan2": (2, 2, "atan2(y, x), the angle of (x, y)"),
    "sinh": (1, 1, "hyperbolic sine"),
    "cosh": (1, 1, "hyperbolic cosine"),
    "tanh": (1, 1, "hyperbolic tangent"),
    "exp": (1, 1, "e to the power x"),
    "log": (1, 1, "natural logarithm"),
    "log10": (1, 1, "base-10 logarithm"),
    "sqrt": (1, 1, "square root"),
    "abs": (1, 1, "absolute value"),
    "min": (2, 8, "smallest argument"),
    "max": (2, 8, "largest argument"),
    "clip": (3, 3, "clip(x, lo, hi)"),
    "floor": (1, 1, "largest integer <= x"),
    "ceil": (1, 1, "smallest integer >= x"),
    "round": (1, 1, "nearest integer (halves to even)"),
    "sign": (1, 1, "-1, 0 or 1"),
    "mod": (2, 2, "mod(a, b) = a - b floor(a / b), the sign of b (as a % b)"),
    "fmod": (2, 2, "fmod(a, b) = a - b trunc(a / b), the sign of a"),
    "hypot": (2, 2, "sqrt(a**2 + b**2)"),
    "smoothstep": (3, 3, "smoothstep(e0, e1, x): 0 below e0, 1 above e1, 3s^2 - 2s^3 between"),
}


class ExpressionError(ChannelError):
    """An expression that cannot be accepted or evaluated.

    Attributes:
        expression: the expression's text.
        column: 1-based column of the offending part (0 when the whole text is at fault).
        reason: what is wrong, without the place.
    """

    def __init__(self, expression: str, column: int, reason: str, name: str = "expression"):
        self.expression = expression
        self.column = column
        self.reason = reason
        self.name = name
        super().__init__(self._message())

    def _message(self) -> str:
        shown = _shown(self.expression)
        if self.column <= 0:
            return f"{self.name} {shown}: {self.reason}"
        return f"{self.name} {shown}, column {self.column}: {self.reason}"

    @property
    def caret(self) -> str:
        """The expression on one line and a ``^`` under the offending column on the next."""
        if len(self.expression) > 120 or "\n" in self.expression:
            return _shown(self.expression)
        pad = " " * max(self.column - 1, 0)
        return f"{self.expression}\n{pad}^"


def _shown(text: str, limit: int = 80) -> str:
    if len(text) > limit:
        return repr(text[:limit]) + f"... ({len(text)} characters)"
    return repr(text)


# ----------------------------------------------------------------------------- parser
class _Parser:
    """Check a Python syntax tree against the whitelist and build :class:`Node` s."""

    def __init__(self, source: str, params: frozenset[str], name: str) -> None:
        self.source = source
        self.params = params
        self.name = name
        self.used: set[str] = set()

    # -- errors
    def fail(self, node: ast.AST | None, reason: str) -> NoReturn:
        col = self.column(node) if node is not None else 0
        if node is not None and col > 0:
            piece = self.fragment(node)
            if piece:
                reason = f"{reason} (at {piece!r})"
        raise ExpressionError(self.source, col, reason, self.name)

    def column(self, node: ast.AST) -> int:
        off = getattr(node, "col_offset", None)
        if off is None:
            return 0
        lineno = getattr(node, "lineno", 1)
        line = self.source.splitlines()[lineno - 1] if self.source.splitlines() else ""
        return len(line.encode("utf-8")[:off].decode("utf-8", errors="ignore")) + 1

    def fragment(self, node: ast.AST) -> str:
        piece = ast.get_source_segment(self.source, node) or ""
        return piece if len(piece) <= 40 else piece[:37] + "..."

    def col(self, node: ast.AST) -> int:
        return self.column(node)

    # -- the tree
    def parse(self) -> Node:
        src = self.source
        if len(src) > MAX_LENGTH:
            raise ExpressionError(
                src, 0, f"too long: {len(src)} characters, at most {MAX_LENGTH}", self.name
            )
        bad = next((i for i, ch in enumerate(src) if not ch.isprintable()), None)
        if bad is not None:
            raise ExpressionError(
                src, bad + 1, f"expected a one-line expression, found {src[bad]!r}", self.name
            )
        if not src.strip():
            raise ExpressionError(src, 0, "empty expression", self.name)
        src = self.source = src.strip()
        try:
            tree = ast.parse(src, mode="eval")
        except SyntaxError as exc:
            col = int(exc.offset or 0)
            raise ExpressionError(
                src, col, f"not a valid expression: {exc.msg}", self.name
            ) from None
        except (RecursionError, MemoryError, ValueError, OverflowError) as exc:
            raise ExpressionError(
                src, 0, f"not a valid expression: {type(exc).__name__}", self.name
            ) from None
        count = sum(1 for _ in ast.walk(tree))
        if count > MAX_NODES:
            raise ExpressionError(
                src, 0, f"too large: {count} syntax nodes, at most {MAX_NODES}", self.name
            )
        return self.node(tree.body, 0)

    def node(self, n: ast.AST, depth: int) -> Node:
        if depth > MAX_DEPTH:
            self.fail(n, f"nested too deeply (more than {MAX_DEPTH} levels)")
        for kinds, reason in REFUSED:
            if isinstance(n, kinds):
                self.fail(n, reason)
        if isinstance(n, ast.Constant):
            return self.constant(n)
        if isinstance(n, ast.Name):
            return self.name_node(n)
        if isinstance(n, ast.BinOp):
            return self.binop(n, depth)
        if isinstance(n, ast.UnaryOp):
            return self.unary(n, depth)
        if isinstance(n, ast.Compare):
            return self.compare(n, depth)
        if isinstance(n, ast.Call):
            return self.call(n, depth)
        self.fail(n, f"{type(n).__name__} is not allowed in an expression")

    def constant(self, n: ast.Constant) -> Node:
        v = n.value
        if isinstance(v, bool) or v is None or v is Ellipsis:
            self.fail(n, f"the constant {v!r} is not allowed; use numbers")
        if isinstance(v, str | bytes):
            self.fail(n, "strings are not allowed")
        if isinstance(v, complex):
            self.fail(n, "complex numbers are not allowed")
        if not isinstance(v, int | float):
            self.fail(n, f"the constant {type(v).__name__} is not allowed")
        if isinstance(v, int) and abs(v) > MAX_CONSTANT:
            self.fail(n, f"number too large: at most {MAX_CONSTANT:g} in size")
        fv = float(v)
        if not math.isfinite(fv) or abs(fv) > MAX_CONSTANT:
            self.fail(n, f"number too large: at most {MAX_CONSTANT:g} in size")
        return _ir.num(fv, self.col(n))

    def name_node(self, n: ast.Name) -> Node:
        ident = n.id
        if ident.startswith("__") or ident.endswith("__"):
            self.fail(n, f"dunder names are not allowed ({ident})")
        if ident in CONSTANTS:
            return _ir.num(CONSTANTS[ident], self.col(n))
        if ident == "t" or ident in self.params:
            if ident != "t":
                self.used.add(ident)
            return Node("var", name=ident, col=self.col(n))
        if ident in FUNCTIONS:
            self.fail(n, f"{ident} is a function: call it, as {ident}(x)")
        known = ["t", *sorted(self.params), *CONSTANTS]
        self.fail(n, f"unknown name {ident!r}; known names: {', '.join(known)}")

    def binop(self, n: ast.BinOp, depth: int) -> Node:
        kind = type(n.op)
        if kind not in BINOPS:
            self.fail(n, f"the operator {BINOP_SYMBOLS.get(kind, kind.__name__)} is not allowed")
        left = self.node(n.left, depth + 1)
        right = self.node(n.right, depth + 1)
        op = BINOPS[kind]
        if op == "pow" and not _ir.contains_var(right):
            with np.errstate(all="ignore"):
                ev = float(_ir.evaluate(right, {}))
            if not (math.isfinite(ev) and abs(ev) <= MAX_EXPONENT):
                shown = f"{ev:.6g}" if math.isfinite(ev) else "not finite"
                self.fail(
                    n.right,
                    f"exponent too large: {shown}; constant exponents are at most "
                    f"{MAX_EXPONENT:g} in size",
                )
        return _ir.make(op, left, right, col=self.col(n))

    def unary(self, n: ast.UnaryOp, depth: int) -> Node:
        operand = self.node(n.operand, depth + 1)
        if isinstance(n.op, ast.USub):
            return _ir.make("neg", operand, col=self.col(n))
        if isinstance(n.op, ast.UAdd):
            return operand
        symbol = {ast.Not: "not", ast.Invert: "~"}.get(type(n.op), type(n.op).__name__)
        self.fail(n, f"the operator {symbol} is not allowed")

    def compare(self, n: ast.Compare, depth: int) -> Node:
        operands = [self.node(n.left, depth + 1)]
        for op, right in zip(n.ops, n.comparators, strict=True):
            if type(op) not in COMPARE:
                symbol = {ast.In: "in", ast.NotIn: "not in", ast.Is: "is", ast.IsNot: "is not"}
                self.fail(n, f"the comparison {symbol.get(type(op), '?')!r} is not allowed")
            operands.append(self.node(right, depth + 1))
        col = self.col(n)
        result: Node | None = None
        for i, op in enumerate(n.ops):
            term = _ir.make(COMPARE[type(op)], operands[i], operands[i + 1], col=col)
            result = term if result is None else _ir.make("mul", result, term, col=col)
        assert result is not None
        return result

    def call(self, n: ast.Call, depth: int) -> Node:
        func = n.func
        if not isinstance(func, ast.Name):
            if isinstance(func, ast.Attribute):
                self.fail(
                    func,
                    "attribute access is not allowed (only the listed functions can be called)",
                )
            self.fail(func, "only the listed functions can be called: " + ", ".join(FUNCTIONS))
        ident = func.id
        if ident.startswith("__") or ident.endswith("__"):
            self.fail(func, f"dunder names are not allowed ({ident})")
        if ident not in FUNCTIONS:
            if ident in CONSTANTS:
                self.fail(func, f"{ident} is a constant, not a function")
            self.fail(func, f"unknown function {ident!r}; known functions: {', '.join(FUNCTIONS)}")
        for a in n.args:
            if isinstance(a, ast.Starred):
                self.fail(a, "starred arguments are not allowed")
        if n.keywords:
            kw = n.keywords[0]
            what = f"{kw.arg}=" if kw.arg is not None else "**"
            self.fail(kw, f"keyword arguments are not allowed ({what})")
        lo, hi, _ = FUNCTIONS[ident]
        count = len(n.args)
        if not lo <= count <= hi:
            expected = str(lo) if lo == hi else f"{lo} to {hi}"
            self.fail(
                n,
                f"{ident}() takes {expected} argument{'s' if hi > 1 else ''}, found {count}",
            )
        args = [self.node(a, depth + 1) for a in n.args]
        col = self.col(n)
        if ident == "smoothstep":
            e0, e1, x = args
            s = _ir.make(
                "clip",
                _ir.make(
                    "div",
                    _ir.make("sub", x, e0, col=col),
                    _ir.make("sub", e1, e0, col=col),
                    col=col,
                ),
                _ir.num(0.0, col),
                _ir.num(1.0, col),
                col=col,
            )
            three_minus = _ir.make(
                "sub", _ir.num(3.0, col), _ir.make("mul", _ir.num(2.0, col), s, col=col), col=col
            )
            return _ir.make("mul", _ir.make("mul", s, s, col=col), three_minus, col=col)
        if ident in ("min", "max"):
            result = args[0]
            for arg in args[1:]:
                result = _ir.make(ident, result, arg, col=col)
            return result
        return _ir.make(ident, *args, col=col)


def _check_param_name(name: object, where: str) -> str:
    if not isinstance(name, str) or not name.isidentifier() or keyword.iskeyword(name):
        raise ChannelError(
            f"{where}.params: {name!r} is not a valid parameter name (an identifier)"
        )
    if name.startswith("__") or name.endswith("__"):
        raise ChannelError(f"{where}.params: {name!r}: dunder names are not allowed")
    if name == "t":
        raise ChannelError(f"{where}.params: 't' is the time; choose another parameter name")
    if name in CONSTANTS or name in FUNCTIONS:
        raise ChannelError(
            f"{where}.params: {name!r} is the name of a built-in constant or function; "
            "choose another"
        )
    return name


@functools.lru_cache(maxsize=512)
def _parsed_text(source: str, params: frozenset[str]) -> tuple[Node, frozenset[str], str]:
    parser = _Parser(source, params, "expression")
    tree = parser.parse()
    return tree, frozenset(parser.used), parser.source


def _parsed(source: str, params: frozenset[str], name: str) -> tuple[Node, frozenset[str], str]:
    """(tree, parameters used, stripped text) of ``source``: parsed once per distinct text
    and parameter names (a scene of many copies of one object parses its expression once;
    the nodes are immutable, so they are shared). Errors name ``name``."""
    try:
        return _parsed_text(source, params)
    except ExpressionError as exc:
        raise ExpressionError(exc.expression, exc.column, exc.reason, name) from None


# --------------------------------------------------------------------------- channel
class Expression(ChannelBase):
    """A scalar channel given by a formula of ``t`` (seconds) and named parameters.

    ``sample(t)`` returns ``t.shape`` values; ``derivative(t, order)`` the exact
    ``order``-th time derivative (animated parameters contribute through their own
    ``derivative``). Build with :func:`expression`.

    Attributes:
        source: the expression's text.
        params: parameter name -> number (float) or scalar channel.
        name: the place named in error messages (e.g. a scene field path).
    """

    shape = ()

    def __init__(
        self,
        source: str,
        params: Mapping[str, ChannelLike] | None = None,
        *,
        name: str = "expression",
    ) -> None:
        if not isinstance(source, str):
            raise ExpressionError(repr(source), 0, "expected the expression as a string", name)
        given = dict(params or {})
        names = frozenset(_check_param_name(k, name) for k in given)
        self._tree, used, stripped = _parsed(source, names, name)
        unused = sorted(names - used)
        if unused:
            raise ExpressionError(
                source,
                0,
                f"parameter{'s' if len(unused) > 1 else ''} {', '.join(map(repr, unused))} "
                f"not used by the expression (a misspelling?); it uses: "
                f"{', '.join(sorted(used)) or 'no parameters'}",
                name,
            )
        values: dict[str, float | Channel] = {}
        for key, value in given.items():
            where = f"{name}.params.{key}"
            if isinstance(value, int | float | np.number) and not isinstance(value, bool):
                v = float(value)
                if not math.isfinite(v):
                    raise ChannelError(f"{where}: expected a finite number, found {value!r}")
                values[key] = v
                continue
            ch = as_channel(value, where)
            shape = channel_shape(ch, where)
            if shape != ():
                raise ChannelError(
                    f"{where}: expected a number or a scalar channel, found a "
                    f"channel of shape {shape}"
                )
            values[key] = ch
        self.source = stripped
        self.name = name
        self.params: dict[str, float | Channel] = values
        self._animated = frozenset(k for k, v in values.items() if not isinstance(v, float))
        self._derivatives: list[Node] = [self._tree]

    def __repr__(self) -> str:
        return f"Expression({self.source!r}, params={sorted(self.params)})"

    def with_params(self, **params: ChannelLike) -> Expression:
        """A copy with some parameters replaced (numbers or scalar channels)."""
        merged: dict[str, ChannelLike] = dict(self.params)
        merged.update(params)
        return Expression(self.source, merged, name=self.name)

    def _env(self, tt: FloatArray) -> dict[str, FloatArray | float]:
        env: dict[str, FloatArray | float] = {"t": tt}
        for key, value in self.params.items():
            env[key] = value if isinstance(value, float) else value.sample(tt)
        return env

    def _tree_of(self, order: int) -> Node:
        while len(self._derivatives) <= order:
            tree = _ir.diff(self._derivatives[-1], self._animated)
            nodes, depth = _ir.size(tree)
            if nodes > MAX_DERIVATIVE_NODES or depth > MAX_DERIVATIVE_DEPTH:
                raise ExpressionError(
                    self.source,
                    0,
                    f"the derivative of order {len(self._derivatives)} is too large to "
                    f"compute: {nodes} operations nested {depth} deep, at most "
                    f"{MAX_DERIVATIVE_NODES} operations nested {MAX_DERIVATIVE_DEPTH} deep",
                    self.name,
                )
            self._derivatives.append(_ir.share(tree))
        return self._derivatives[order]

    def _run(self, tree: Node, tt: FloatArray, order: int) -> FloatArray:
        env = self._env(tt)
        cache: dict[tuple[str, int], FloatArray] = {}

        def dparam(key: str, k: int) -> FloatArray:
            if (key, k) not in cache:
                ch = self.params[key]
                cache[(key, k)] = derivative_of(ch, tt, k, f"{self.name}.params.{key}")  # type: ignore[arg-type]
            return cache[(key, k)]

        with np.errstate(all="ignore"):
            out = np.array(
                np.broadcast_to(_ir.evaluate(tree, env, dparam), tt.shape), dtype=np.float64
            )
        finite = np.isfinite(out)
        big = order == 0 and bool(np.any(np.abs(out[finite]) > MAX_RESULT))
        if finite.all() and not big:
            return out
        what = "derivative" if order else "value"
        if order > 1:
            what = f"derivative of order {order}"
        bad = ~finite if not finite.all() else np.abs(out) > MAX_RESULT
        i = np.unravel_index(int(np.flatnonzero(bad)[0]), out.shape)
        at = {k: (v if isinstance(v, float) else v[i]) for k, v in env.items()}
        if finite.all():
            raise ExpressionError(
                self.source,
                0,
                f"{what} too large: {out[i]:.6g} at t = {tt[i]:g} (at most {MAX_RESULT:g})",
                self.name,
            )

        def dparam1(key: str, k: int) -> FloatArray:
            return dparam(key, k)[i]

        with np.errstate(all="ignore"):
            culprit = _ir.locate_non_finite(tree, at, dparam1)
        col = culprit.col if culprit is not None else 0
        raise ExpressionError(
            self.source, col, f"{what} is not finite ({out[i]}) at t = {tt[i]:g}", self.name
        )

    def sample(self, t: ArrayLike) -> FloatArray:
        """Values at times ``t`` (seconds, any shape) -> ``t.shape``."""
        tt = np.asarray(t, dtype=np.float64)
        return self._run(self._tree, tt, 0)

    def derivative(self, t: ArrayLike, order: int = 1) -> FloatArray:
        """Exact ``order``-th time derivative at ``t`` -> ``t.shape`` (per second**order)."""
        k = check_order(order, MAX_ORDER, who=f"{self.name}.derivative")
        tt = np.asarray(t, dtype=np.float64)
        return self._run(self._tree_of(k), tt, k)


def expression(
    source: str, params: Mapping[str, ChannelLike] | None = None, *, name: str = "expression"
) -> Expression:
    """A scalar channel given by a formula of ``t`` and named parameters.

    Args:
        source: one line of Python syntax, e.g. ``"abs(sin(omega*t + theta0)) * exp(-k*t)"``;
            the names allowed are ``t`` (seconds), the keys of ``params``, and ``pi``,
            ``e``, ``tau``; the functions allowed are those of :data:`FUNCTIONS`.
        params: name -> a number or a scalar channel (animated parameter). Every
            parameter must be used by the expression.
        name: the place named in error messages, e.g. a scene field path.

    Returns:
        An :class:`Expression` channel: ``sample(t)`` -> ``t.shape``.

    Raises:
        ExpressionError: on a name, operation or call outside the whitelist, on too large
            or too deeply nested text, on a bad parameter; the message names the column.
    """
    return Expression(source, params, name=name)
