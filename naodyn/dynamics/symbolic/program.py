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
:class:`~naodyn.dynamics.symbolic.straight_line.StraightLine`, the data the on-disk cache stores and the only thing
Python source is printed from (:mod:`naodyn.dynamics.symbolic.straight_line`, where its grammar is).
"""

from __future__ import annotations

import ast
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TypeAlias

import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

from naodyn.dynamics.symbolic.straight_line import StraightLine, from_ast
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
        :func:`ast.parse` and converted node by node into the closed grammar of
        :mod:`naodyn.dynamics.symbolic.straight_line` (:func:`~naodyn.dynamics.symbolic.straight_line.from_ast`)."""
        p = _Printer()
        registers: dict[str, int] = {str(s): i for i, s in enumerate(a for group in self.args for a in group)}
        exprs = [p.doprint(e) for _, e in self.body] + [p.doprint(o) for o in self.outputs]
        tree = ast.parse("\n".join(exprs))
        if len(tree.body) != len(exprs):
            raise InvalidStraightLine(f"{self.name}: the printed expressions did not parse one per line")
        body = []
        for (s, _), stmt in zip(self.body, tree.body):
            body.append(from_ast(stmt, registers))
            registers[str(s)] = len(registers)
        outputs = [from_ast(stmt, registers) for stmt in tree.body[len(self.body) :]]
        return StraightLine(tuple(len(group) for group in self.args), tuple(body), tuple(outputs), self.parameters)
