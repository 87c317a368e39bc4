"""Straight-line symbolic programs with exact differentiation and Python code generation.

A full SymPy expansion of a 12-joint Lagrangian does not scale (docs/thesis.md#symbolic-cost: the Christoffel route
is still differentiating after 600 s). The remedy used by SYMORO and SymPyBotics is to keep every non-trivial
intermediate quantity — a sine, a rotation entry, a CoM coordinate — as a fresh symbol bound to a *small*
expression of earlier symbols. Expressions never swell, and derivatives follow by the chain rule through the
program:

* :meth:`Program.forward` — forward mode: the derivative of every intermediate along one direction (a seed per
  input), itself appended to the program as new intermediates. Used for the time derivative d/dt (seeds
  q → q̇, q̇ → q̈) and for ∂/∂q̇_j.
* :meth:`Program.gradient` — reverse mode: the partial derivatives of one scalar with respect to every input in
  one backward sweep (∂L/∂q and ∂L/∂q̇ of eq. 3.53 at once).

:meth:`Program.compile` keeps only what the requested outputs need, as one Python function: run with ``math``'s
functions on plain floats it is the fastest path for one state, with NumPy's it broadcasts over a batch of states.
Identical expressions are bound once (hash-consing), which is the common-subexpression elimination.

**Straight-line code as data.** :meth:`GeneratedFunction.straight_line` turns a compiled function into a
:class:`StraightLine`: plain JSON-compatible data (numbered registers, numeric constants and a closed set of
operations), which is what the on-disk cache stores. Python source is only ever written *from* such data, by
:meth:`StraightLine.source`, which is also the validator: every node must belong to the grammar below, every
register must be defined before it is read, nothing else is accepted. The text it returns can therefore contain
only assignments of arithmetic over local names and numbers, calls of ``sin``, ``cos`` and ``sqrt``, and a
``return`` of the outputs — whatever data it was given. Grammar (``expr``, a JSON value):

=================================  ==========================================================================
``r`` (an int)                     register ``r``: the inputs are 0 … n−1 (argument vectors in order), body
                                   statement k defines register n + k; ``r`` must be already defined
``["k", c]``                       a constant: a finite float (JSON ``2.0``, not ``2``)
``["sum", e, "+"|"-", e, …]``      a left-to-right chain ``e + e - e …`` (at least two terms)
``["prod", e, "*"|"/", e, …]``     a left-to-right chain ``e * e / e …`` (at least two factors)
``["neg", e]``                     ``-e``
``["pow", e, c]``                  ``e ** c`` for a number c (int or float), abs(c) <= 64
``["sin"|"cos"|"sqrt", e]``        the function (``math``'s for one state, NumPy's for a batch)
=================================  ==========================================================================

Nesting is limited to :data:`MAX_DEPTH` levels. The data is taken from the parse of the printer's own output
(:func:`ast.parse`), one node per node, and printed back fully parenthesised: the compiled code has the same syntax
tree as the printed expressions but for int constants, printed as floats (exact: each is a small integer, and
Python and NumPy turn an int operand into that float before a float operation), so it computes bit for bit the same
numbers. With float constants and float inputs every intermediate is a float: no data can build huge integers.
"""

from __future__ import annotations

import ast
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TypeAlias

import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

from naodyn.errors import InvalidStraightLine

Expr: TypeAlias = sp.Expr


class Program:
    """An ordered list of definitions ``x_k = expr(inputs, x_0 … x_{k−1})`` over a set of input symbols."""

    def __init__(self, inputs: Iterable[sp.Symbol]):
        self.inputs: tuple[sp.Symbol, ...] = tuple(inputs)
        self.defs: dict[sp.Symbol, Expr] = {}
        self._bound: dict[Expr, sp.Symbol] = {}
        self._trig: dict[Expr, sp.Symbol] = {}
        self._partials: dict[sp.Symbol, dict[sp.Symbol, Expr]] = {}

    def __len__(self) -> int:
        return len(self.defs)

    def let(self, expr: object) -> Expr:
        """Bind ``expr`` to a fresh intermediate (or return it as it is when it is a number, a symbol or ±symbol)."""
        e = sp.sympify(expr)
        if e.is_Atom or (e.is_Mul and len(e.args) == 2 and e.args[0].is_Number and e.args[1].is_Symbol):
            return e
        e = e.xreplace(self._trig) if self._trig else e
        known = self._bound.get(e)
        if known is not None:
            return known
        s = sp.Symbol(f"x{len(self.defs)}", real=True)
        self.defs[s] = e
        self._bound[e] = s
        if isinstance(e, (sp.sin, sp.cos)):
            self._trig[e] = s
        return s

    def vector(self, exprs: Iterable[object]) -> list[Expr]:
        """``let`` each entry."""
        return [self.let(e) for e in exprs]

    def dependencies(self, exprs: Iterable[Expr]) -> set[sp.Symbol]:
        """The intermediates that ``exprs`` need, transitively."""
        needed: set[sp.Symbol] = set()
        stack = [a for e in exprs for a in sp.sympify(e).free_symbols]
        while stack:
            s = stack.pop()
            if s in needed or s not in self.defs:
                continue
            needed.add(s)
            stack.extend(self.defs[s].free_symbols)
        return needed

    def partials(self, s: sp.Symbol) -> dict[sp.Symbol, Expr]:
        """The local partial derivatives ∂x_s/∂a of the definition of ``s`` in each symbol a it reads — computed
        once and shared by every forward and reverse sweep (the mass matrix alone takes one sweep per column)."""
        known = self._partials.get(s)
        if known is None:
            e = self.defs[s]
            known = self._partials[s] = {a: e.diff(a) for a in e.free_symbols}
        return known

    def forward(self, seeds: dict[sp.Symbol, Expr], only: Iterable[Expr] | None = None) -> dict[sp.Symbol, Expr]:
        """Forward-mode derivative along the direction given by ``seeds`` (input → its derivative).

        Returns the derivative of every input and intermediate that has a non-zero one — of those that ``only``
        needs, when given — each bound in the program.
        """
        deriv: dict[sp.Symbol, Expr] = {k: self.let(v) for k, v in seeds.items() if v != 0}
        wanted = None if only is None else self.dependencies(only)
        for s, e in list(self.defs.items()):
            if wanted is not None and s not in wanted:
                continue
            if not e.free_symbols & deriv.keys():
                continue
            terms = [d * deriv[a] for a, d in self.partials(s).items() if a in deriv]
            if terms:
                d = self.let(sp.Add(*terms))
                if d != 0:
                    deriv[s] = d
        return deriv

    def expand(self, expr: Expr) -> Expr:
        """``expr`` in the inputs alone (every intermediate substituted back) — for display on small chains only:
        the whole 12-joint expressions run to 10⁵ operations."""
        e = sp.sympify(expr)
        while syms := e.free_symbols & self.defs.keys():
            e = e.xreplace({s: self.defs[s] for s in syms})
        return e

    def tangent(self, expr: Expr, deriv: dict[sp.Symbol, Expr]) -> Expr:
        """The derivative of any expression of program symbols along a direction computed by :meth:`forward`."""
        e = sp.sympify(expr)
        if e.is_Symbol:
            return deriv.get(e, sp.Integer(0))
        return self.let(sp.Add(*(e.diff(a) * deriv[a] for a in e.free_symbols if a in deriv)))

    def gradient(self, output: Expr, wrt: Sequence[sp.Symbol]) -> list[Expr]:
        """Reverse-mode partial derivatives of the scalar ``output`` with respect to each symbol of ``wrt``."""
        adjoint: dict[sp.Symbol, list[Expr]] = {}

        def seed(e: Expr, weight: Expr) -> None:
            for a in e.free_symbols:
                adjoint.setdefault(a, []).append(e.diff(a) * weight)

        if output.is_Symbol and output in self.defs:
            adjoint[output] = [sp.Integer(1)]
        else:
            seed(output, sp.Integer(1))
        for s in reversed(list(self.defs)):
            parts = adjoint.pop(s, None)
            if not parts:
                continue
            bar = self.let(sp.Add(*parts))
            if bar != 0:
                for a, d in self.partials(s).items():
                    adjoint.setdefault(a, []).append(d * bar)
        return [self.let(sp.Add(*adjoint.get(w, []))) for w in wrt]

    def substitute(self, values: dict[sp.Symbol, Expr]) -> dict[sp.Symbol, Expr]:
        """Constant-fold the program for fixed inputs (e.g. q̈ = 0): a map symbol → folded value, for use in compile."""
        folded: dict[sp.Symbol, Expr] = dict(values)
        for s, e in self.defs.items():
            if e.free_symbols & folded.keys():
                folded[s] = self.let(e.xreplace(folded))
        return folded

    def compile(
        self,
        name: str,
        args: Sequence[Sequence[sp.Symbol]],
        outputs: Sequence[Expr],
        parameters: dict[sp.Symbol, float] | None = None,
    ) -> GeneratedFunction:
        """``name(*args) -> outputs`` as a :class:`GeneratedFunction`: dead code removed, irrational constants as
        floats, then common subexpressions across all its statements shared (``sympy.cse``). ``parameters`` are
        symbols that are neither inputs nor intermediates (numbers left free): each is bound to its value by one
        of the first statements, in the order given, whether the outputs need it or not — so that
        :meth:`StraightLine.bind` can give them other values."""
        parameters = parameters or {}
        needed = self.dependencies(outputs)
        body = [(s, _float_constants(e)) for s, e in self.defs.items() if s in needed]
        outs = [_float_constants(sp.sympify(o)) for o in outputs]
        shared, reduced = sp.cse([e for _, e in body] + outs, symbols=sp.numbered_symbols("c"), optimizations=None)
        pending = dict(shared)
        program: list[tuple[sp.Symbol, Expr]] = [(p, sp.Float(v, 17)) for p, v in parameters.items()]

        def emit_needed(e: Expr) -> None:
            for a in sorted(e.free_symbols & pending.keys(), key=str):
                if a in pending:
                    definition = pending.pop(a)
                    emit_needed(definition)
                    program.append((a, definition))

        for (s, _), e in zip(body, reduced):
            emit_needed(e)
            program.append((s, e))
        outs = reduced[len(body) :]
        for o in outs:
            emit_needed(o)
        return GeneratedFunction(name, tuple(tuple(a) for a in args), tuple(program), tuple(outs), len(parameters))


class _Printer(PythonCodePrinter):
    """Plain ``sin(x)``/``sqrt(x)`` names (bound to math or numpy by the caller) and full float precision."""

    def __init__(self) -> None:
        super().__init__({"fully_qualified_modules": False, "standard": "python3"})

    def _print_Float(self, expr: sp.Float) -> str:
        return repr(float(expr))

    def _print_Rational(self, expr: sp.Rational) -> str:
        return repr(float(expr))

    def _print_Half(self, expr: sp.Rational) -> str:
        return "0.5"

    def _print_Pow(self, expr: sp.Pow, rational: bool = False) -> str:
        base, exp = expr.args
        if exp == 2:
            b = self._print(base)
            return f"({b})*({b})" if not base.is_Symbol else f"{b}*{b}"
        if exp == -1:
            return f"1.0/({self._print(base)})"
        if exp == sp.Rational(1, 2):
            return f"sqrt({self._print(base)})"
        return super()._print_Pow(expr, rational)


def _float_constants(e: Expr) -> Expr:
    """Exact irrational constants (√2, …) as floats, so the generated code does not recompute them."""
    constants = {a: sp.Float(a.evalf(20), 17) for a in e.atoms(sp.Pow) if a.is_number}
    return e.xreplace(constants) if constants else e


@dataclass(frozen=True)
class GeneratedFunction:
    """A compiled straight-line program: ``body`` definitions, then ``outputs``, over the argument vectors ``args``;
    the first ``parameters`` definitions bind parameters to numbers."""

    name: str
    args: tuple[tuple[sp.Symbol, ...], ...]
    body: tuple[tuple[sp.Symbol, Expr], ...]
    outputs: tuple[Expr, ...]
    parameters: int = 0

    def straight_line(self) -> StraightLine:
        """The function as data (:class:`StraightLine`): each expression printed as Python, parsed back with
        :func:`ast.parse` and converted node by node into the closed grammar of the module docstring."""
        p = _Printer()
        registers: dict[str, int] = {str(s): i for i, s in enumerate(a for group in self.args for a in group)}
        exprs = [p.doprint(e) for _, e in self.body] + [p.doprint(o) for o in self.outputs]
        tree = ast.parse("\n".join(exprs))
        if len(tree.body) != len(exprs):
            raise InvalidStraightLine(f"{self.name}: the printed expressions did not parse one per line")
        body = []
        for (s, _), stmt in zip(self.body, tree.body):
            body.append(_from_ast(stmt, registers))
            registers[str(s)] = len(registers)
        outputs = [_from_ast(stmt, registers) for stmt in tree.body[len(self.body) :]]
        return StraightLine(tuple(len(group) for group in self.args), tuple(body), tuple(outputs), self.parameters)


_CALLS = ("sin", "cos", "sqrt")
_CHAINS = {"sum": ("+", "-"), "prod": ("*", "/")}
_BINOPS = {ast.Add: ("sum", "+"), ast.Sub: ("sum", "-"), ast.Mult: ("prod", "*"), ast.Div: ("prod", "/")}

#: Deepest nesting of expression nodes a :class:`StraightLine` may have (Python's parser takes 200 parentheses).
MAX_DEPTH = 100

#: Largest magnitude of an exponent.
MAX_EXPONENT = 64


def _from_ast(node: ast.AST, registers: dict[str, int]) -> object:
    """One parsed expression of the printer as grammar data; anything outside the grammar raises."""
    if isinstance(node, ast.Expr):
        return _from_ast(node.value, registers)
    if isinstance(node, ast.Name) and node.id in registers:
        return registers[node.id]
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
        return ["k", float(node.value)]
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        return ["neg", _from_ast(node.operand, registers)]
    if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
        kind = _BINOPS[type(node.op)][0]
        tail: list[object] = []
        while isinstance(node, ast.BinOp) and _BINOPS.get(type(node.op), ("",))[0] == kind:  # left-associative
            tail[:0] = [_BINOPS[type(node.op)][1], _from_ast(node.right, registers)]
            node = node.left
        return [kind, _from_ast(node, registers), *tail]
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Pow):
        exponent = node.right
        sign = 1
        if isinstance(exponent, ast.UnaryOp) and isinstance(exponent.op, ast.USub):
            exponent, sign = exponent.operand, -1
        value = exponent.value if isinstance(exponent, ast.Constant) else None
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return ["pow", _from_ast(node.left, registers), sign * value]
    if (
        isinstance(node, ast.Call)
        and isinstance(node.func, ast.Name)
        and node.func.id in _CALLS
        and len(node.args) == 1
        and not node.keywords
    ):
        return [node.func.id, _from_ast(node.args[0], registers)]
    raise InvalidStraightLine(f"the code printer produced {ast.unparse(node)!r}, outside the straight-line grammar")


def _constant(c: object, exponent: bool = False) -> str:
    if type(c) is float and math.isfinite(c) and (not exponent or abs(c) <= MAX_EXPONENT):
        text = repr(c)
    elif exponent and type(c) is int and abs(c) <= MAX_EXPONENT:
        text = repr(c)
    else:
        what = f"an int or float within +-{MAX_EXPONENT}" if exponent else "a finite float"
        raise InvalidStraightLine(f"constant {c!r:.40} is not {what}")
    return f"({text})" if text.startswith("-") else text


@dataclass(frozen=True)
class StraightLine:
    """A generated function as data in the grammar of the module docstring: ``inputs`` the length of each argument
    vector, ``body`` one expression per statement (statement k defines register sum(inputs) + k), ``outputs`` the
    returned expressions. Made by :meth:`GeneratedFunction.straight_line` or read back by :meth:`from_json`."""

    inputs: tuple[int, ...]
    body: tuple[object, ...]
    outputs: tuple[object, ...]
    parameters: int = 0

    def bind(self, values: Sequence[float]) -> StraightLine:
        """The same function with other parameter values: statement k (k < ``parameters``) becomes
        ``["k", values[k]]``, the rest is unchanged. The result has no parameters left to bind."""
        if len(values) != self.parameters:
            raise InvalidStraightLine(f"{len(values)} parameter values for {self.parameters} parameters")
        constants = tuple(["k", float(v)] for v in values)
        return StraightLine(self.inputs, constants + self.body[self.parameters :], self.outputs)

    @property
    def operations(self) -> int:
        """Arithmetic operations and function calls the function executes: n − 1 per chain of n operands, one per
        ``neg``, ``pow``, ``sin``, ``cos``, ``sqrt``."""
        count, stack = 0, [*self.body, *self.outputs]
        while stack:
            node = stack.pop()
            if type(node) is list and node and node[0] != "k":
                operands = node[1::2] if node[0] in _CHAINS else node[1:2]
                count += len(operands) - 1 if node[0] in _CHAINS else 1
                stack.extend(operands)
        return count

    def to_json(self) -> dict[str, object]:
        return {"inputs": list(self.inputs), "body": list(self.body), "outputs": list(self.outputs)}

    @classmethod
    def from_json(cls, data: object, inputs: Sequence[int], outputs: int) -> StraightLine:
        """The data ``data`` (parsed JSON) as a :class:`StraightLine` with argument vectors of the lengths
        ``inputs`` and ``outputs`` results; raises :class:`~naodyn.errors.InvalidStraightLine` if its shape is
        wrong. The expressions themselves are checked node by node when :meth:`source` prints them."""
        if not isinstance(data, dict) or set(data) != {"inputs", "body", "outputs"}:
            raise InvalidStraightLine("a function must be an object with exactly inputs, body and outputs")
        if data["inputs"] != list(inputs) or any(type(n) is not int for n in data["inputs"]):
            raise InvalidStraightLine(f"inputs {data['inputs']!r:.60}; expected {list(inputs)}")
        if not isinstance(data["body"], list) or not isinstance(data["outputs"], list):
            raise InvalidStraightLine("body and outputs must be lists")
        if len(data["outputs"]) != outputs:
            raise InvalidStraightLine(f"{len(data['outputs'])} outputs; expected {outputs}")
        return cls(tuple(inputs), tuple(data["body"]), tuple(data["outputs"]))

    def source(self, name: str, prefixes: Sequence[str]) -> str:
        """Python source of ``name(a0, a1, …) -> tuple``, argument vector k unpacked into ``{prefixes[k]}0, …``, body
        registers named ``x0, …``. The arguments are sequences of floats, or arrays (n, …) that broadcast over a
        batch of states when ``sin``, ``cos`` and ``sqrt`` are NumPy's. ``name`` and ``prefixes`` must be identifiers
        chosen by naodyn (never data); the rest is printed from the data, and raises
        :class:`~naodyn.errors.InvalidStraightLine` at the first node outside the grammar."""
        if not name.isidentifier() or len(prefixes) != len(self.inputs) or not all(p.isidentifier() for p in prefixes):
            raise InvalidStraightLine(f"bad function name {name!r} or argument prefixes {prefixes!r}")
        names = [f"{p}{i}" for p, n in zip(prefixes, self.inputs) for i in range(n)]
        params = ", ".join(f"a{k}" for k in range(len(self.inputs)))
        lines = [f"def {name}({params}):"]
        start = 0
        for k, n in enumerate(self.inputs):
            if n:
                lines.append(f"    {', '.join(names[start : start + n])}, = a{k}")
            start += n
        for k, expr in enumerate(self.body):
            text = _emit(expr, names, 0)
            names.append(f"x{k}")
            lines.append(f"    x{k} = {text}")
        lines.append(f"    return ({', '.join(_emit(o, names, 0) for o in self.outputs)},)")
        return "\n".join(lines) + "\n"


def _emit(node: object, names: list[str], depth: int) -> str:
    """Python text of one grammar node over the registers ``names`` defined so far (the validator)."""
    if type(node) is int:
        if 0 <= node < len(names):
            return names[node]
        raise InvalidStraightLine(f"register {node} is not defined before its use")
    if type(node) is not list or not node or type(node[0]) is not str:
        raise InvalidStraightLine(f"{node!r:.60} is not an expression of the straight-line grammar")
    if depth >= MAX_DEPTH:
        raise InvalidStraightLine(f"expression nested deeper than {MAX_DEPTH} levels")
    op, n = node[0], len(node)
    if op == "k" and n == 2:
        return _constant(node[1])
    if op in _CHAINS and n >= 4 and n % 2 == 0:
        allowed = _CHAINS[op]
        parts = [_emit(node[1], names, depth + 1)]
        for i in range(2, n, 2):
            sym = node[i]
            if type(sym) is not str or sym not in allowed:
                raise InvalidStraightLine(f"{sym!r:.20} is not an operator of a {op} chain")
            parts += [sym, _emit(node[i + 1], names, depth + 1)]
        return f"({' '.join(parts)})"
    if op == "neg" and n == 2:
        return f"(-{_emit(node[1], names, depth + 1)})"
    if op == "pow" and n == 3:
        return f"({_emit(node[1], names, depth + 1)}**{_constant(node[2], exponent=True)})"
    if op in _CALLS and n == 2:
        return f"{op}({_emit(node[1], names, depth + 1)})"
    raise InvalidStraightLine(f"{op!r:.20} with {n - 1} operands is not an operation of the straight-line grammar")
