"""fuzzylite's Function formulas <-> `.fz` formula expressions.

fuzzylite writes a Function term's formula infix (`lt(x, 0.333) * (x - 0) /
0.333`), with its own function names and `~` for negation. `.fz` formula
terms (`formula(...)`) hold the same arithmetic as IR expressions. What the
two share: numbers, names, `+ - * /` (left-associative, `*` and `/` above
`+` and `-`), negation, parentheses and the functions below. fuzzylite's other
operators are `.fz` functions with the same value: `a ^ b` and `a ** b` are
`pow(a, b)`, `a % b` is `mod(a, b)` (numpy's remainder), `a and b`, `a or b`
and `!a` are `logical_and(a, b)`, `logical_or(a, b)` and `logical_not(a)` (1
or 0; any number but 0 is true, NaN too), read with fuzzylite's precedence.
Anything else (functions `.fz` lacks) is reported, not guessed.
"""

from __future__ import annotations

import re
from typing import List, Optional, Tuple

from .. import ir
from ..check_rules import FUNCTIONS
from ..format import format_number

# fuzzylite's function names -> .fz's (the same but for these)
ALIASES = {"fabs": "abs"}
# .fz functions that fuzzylite writes as operators: name -> (operator, arity)
OPERATORS = {"mod": ("%", 2), "logical_and": ("and", 2), "logical_or": ("or", 2),
             "logical_not": ("!", 1)}

_TOKEN = re.compile(r"\s*(?:(?P<num>(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?)"
                    r"|(?P<name>[A-Za-z_][A-Za-z0-9_]*)|(?P<op>\.-|\.\+|\*\*|[-+*/(),~^%!<>=&|]))")


class FormulaError(ValueError):
    """A formula that cannot be read (`unsupported`: one `.fz` cannot hold yet; else
    not a formula); the message says what."""

    def __init__(self, message: str, unsupported: bool = False):
        super().__init__(message)
        self.unsupported = unsupported


def parse_formula(text: str) -> ir.Expr:
    """fuzzylite formula text -> IR expression (FormulaError when it cannot)."""
    toks: List[Tuple[str, str]] = []
    pos = 0
    text = text.strip()
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if m is None or m.end() == pos:
            raise FormulaError(f"cannot read the formula at {text[pos:pos + 10]!r}")
        pos = m.end()
        kind = m.lastgroup
        toks.append((kind, m.group(kind)))
    p = _Parser(toks)
    e = p.disjunction()
    if p.peek() is not None:
        raise FormulaError(f"unexpected {p.peek()[1]!r} in the formula")
    return e


class _Parser:
    def __init__(self, toks):
        self.toks = toks
        self.i = 0

    def peek(self) -> Optional[Tuple[str, str]]:
        return self.toks[self.i] if self.i < len(self.toks) else None

    def take(self) -> Tuple[str, str]:
        t = self.peek()
        if t is None:
            raise FormulaError("the formula ends too early")
        self.i += 1
        return t

    def op(self, *ops) -> Optional[str]:
        t = self.peek()
        if t is not None and t[0] == "op" and t[1] in ops:
            self.i += 1
            return t[1]
        return None

    # fuzzylite's precedence, loosest first: or, and, + -, * / %, then ^ ** .- .+
    # (right-associative), then the prefix ~ and ! (tightest): `~x ^ 2` is (-x)^2,
    # `.-x ^ 2` is -(x^2). fuzzylite reads no prefix '-': here it is `.-`, so `-x ^ 2`
    # is -(x^2), as in mathematics. Operators without a .fz one become its functions.
    def disjunction(self) -> ir.Expr:
        e = self.conjunction()
        while self._word("or"):
            e = ir.Call("logical_or", (e, self.conjunction()))
        return e

    def conjunction(self) -> ir.Expr:
        e = self.sum()
        while self._word("and"):
            e = ir.Call("logical_and", (e, self.sum()))
        return e

    def _word(self, w: str) -> bool:
        t = self.peek()
        if t is not None and t == ("name", w):
            self.i += 1
            return True
        return False

    def sum(self) -> ir.Expr:
        e = self.product()
        while (o := self.op("+", "-")) is not None:
            e = ir.BinOp(o, e, self.product())
        return e

    def product(self) -> ir.Expr:
        e = self.power()
        while (o := self.op("*", "/", "%")) is not None:
            r = self.power()
            e = ir.Call("mod", (e, r)) if o == "%" else ir.BinOp(o, e, r)
        return e

    def power(self) -> ir.Expr:
        if self.op(".-", "-") is not None:  # a prefix '-' as in mathematics: -x^2 = -(x^2)
            return ir.Neg(self.power())
        if self.op(".+") is not None:
            return self.power()
        e = self.unary()
        if self.op("^", "**") is not None:
            return ir.Call("pow", (e, self.power()))
        return e

    def unary(self) -> ir.Expr:
        if self.op("~") is not None:
            return ir.Neg(self.unary())
        if self.op("!") is not None:
            return ir.Call("logical_not", (self.unary(),))
        if self.op("+") is not None:
            return self.unary()
        e = self.atom()
        t = self.peek()
        if t is not None and t[0] == "op" and t[1] in ("!", "<", ">", "=", "&", "|"):
            raise FormulaError(f"the operator {t[1]!r}", unsupported=True)
        return e

    def atom(self) -> ir.Expr:
        kind, v = self.take()
        if kind == "num":
            return ir.Lit(ir.Num(float(v)))
        if kind == "name":
            if self.op("(") is not None:
                args = []
                if self.op(")") is None:
                    args.append(self.disjunction())
                    while self.op(",") is not None:
                        args.append(self.disjunction())
                    if self.op(")") is None:
                        raise FormulaError("a ')' is missing in the formula")
                func = ALIASES.get(v, v)
                if func == "pi" and not args:  # fuzzylite's pi() is pi
                    return ir.Lit(ir.Num(3.141592653589793))
                if func not in FUNCTIONS:
                    raise FormulaError(f"the function '{v}'", unsupported=True)
                return ir.Call(func, tuple(args))
            if v in ("and", "or"):
                raise FormulaError(f"the operator '{v}' without a left operand")
            if v == "pi":
                return ir.Lit(ir.Num(3.141592653589793))
            if v in ("inf", "nan"):  # fuzzylite reads them as numbers
                return ir.Lit(ir.Num(float(v)))
            return ir.Var(v)
        if kind == "op" and v == "(":
            e = self.disjunction()
            if self.op(")") is None:
                raise FormulaError("a ')' is missing in the formula")
            return e  # the tree keeps the grouping; the formatter writes the parentheses
        raise FormulaError(f"unexpected {v!r} in the formula")


names_in = ir.names_in  # the names an expression reads (also used by plot and lint)


def write_formula(e) -> str:
    """An IR expression as fuzzylite formula text (every operation parenthesised,
    negation as `~`, so fuzzylite reads back exactly this association)."""
    if isinstance(e, ir.Paren):
        return write_formula(e.inner)
    if isinstance(e, ir.Lit):
        return format_number(e.value.value)
    if isinstance(e, ir.Var):
        return e.name
    if isinstance(e, ir.Neg):
        return f"~({write_formula(e.operand)})"
    if isinstance(e, ir.BinOp):
        return f"({write_formula(e.left)} {e.op} {write_formula(e.right)})"
    if isinstance(e, ir.Call):
        args = [write_formula(a) for a in e.args]
        if e.func in OPERATORS:
            op, _ = OPERATORS[e.func]
            return f"!({args[0]})" if op == "!" else f"({args[0]} {op} {args[1]})"
        if e.func == "clip":  # fuzzylite has no clip: min(max(x, lo), hi), as .fz computes it
            return f"min(max({args[0]}, {args[1]}), {args[2]})"
        if e.func in ("min", "max") and len(args) > 2:  # fuzzylite's take two: fold left
            acc = args[0]
            for a in args[1:]:
                acc = f"{e.func}({acc}, {a})"
            return acc
        return f"{e.func}({', '.join(args)})"
    raise FormulaError("a formula is arithmetic", unsupported=True)
