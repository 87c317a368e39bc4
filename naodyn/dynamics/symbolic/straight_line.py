"""Straight-line code as data: the representation of a generated function that the on-disk cache stores, and the
one printer of Python source from it.

:meth:`~naodyn.dynamics.symbolic.program.GeneratedFunction.straight_line` turns a compiled function into a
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
import keyword
import math
from collections.abc import Sequence
from dataclasses import dataclass

from naodyn.errors import InvalidStraightLine

_CALLS = ("sin", "cos", "sqrt")
_CHAINS = {"sum": ("+", "-"), "prod": ("*", "/")}
_BINOPS = {ast.Add: ("sum", "+"), ast.Sub: ("sum", "-"), ast.Mult: ("prod", "*"), ast.Div: ("prod", "/")}

#: Deepest nesting of expression nodes a :class:`StraightLine` may have (Python's parser takes 200 parentheses).
MAX_DEPTH = 100

#: Largest magnitude of an exponent.
MAX_EXPONENT = 64


def from_ast(node: ast.AST, registers: dict[str, int]) -> object:
    """One parsed expression of the printer as grammar data; anything outside the grammar raises."""
    if isinstance(node, ast.Expr):
        return from_ast(node.value, registers)
    if isinstance(node, ast.Name) and node.id in registers:
        return registers[node.id]
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
        return ["k", float(node.value)]
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        return ["neg", from_ast(node.operand, registers)]
    if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
        kind = _BINOPS[type(node.op)][0]
        tail: list[object] = []
        while isinstance(node, ast.BinOp) and _BINOPS.get(type(node.op), ("",))[0] == kind:  # left-associative
            tail[:0] = [_BINOPS[type(node.op)][1], from_ast(node.right, registers)]
            node = node.left
        return [kind, from_ast(node, registers), *tail]
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Pow):
        exponent = node.right
        sign = 1
        if isinstance(exponent, ast.UnaryOp) and isinstance(exponent.op, ast.USub):
            exponent, sign = exponent.operand, -1
        value = exponent.value if isinstance(exponent, ast.Constant) else None
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return ["pow", from_ast(node.left, registers), sign * value]
    if (
        isinstance(node, ast.Call)
        and isinstance(node.func, ast.Name)
        and node.func.id in _CALLS
        and len(node.args) == 1
        and not node.keywords
    ):
        return [node.func.id, from_ast(node.args[0], registers)]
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
    returned expressions. Made by :meth:`~naodyn.dynamics.symbolic.program.GeneratedFunction.straight_line` or read
    back by :meth:`from_json`."""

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
        if not _identifier(name) or len(prefixes) != len(self.inputs) or not all(map(_identifier, prefixes)):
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


def _identifier(text: object) -> bool:
    """Whether ``text`` is a name Python source can define and read: an identifier, not a keyword."""
    return type(text) is str and text.isidentifier() and not keyword.iskeyword(text)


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
