"""IEC 61131-7 Fuzzy Control Language (`.fcl`) text <-> the engine model.

One FUNCTION_BLOCK with VAR_INPUT / VAR_OUTPUT declarations, a FUZZIFY
section per input, a DEFUZZIFY section per output and RULEBLOCKs. The reader
takes the standard and the dialects jFuzzyLogic and fuzzylite write:

- terms: points `(x, y) (x, y) ...`, singletons `5` / `SINGLETON 5` (1 at 5
  only: Rectangle(5, 5) on an input, a TSK constant on a COGS output, an error
  under an integral METHOD),
  jFuzzyLogic's `TRIAN a b c`, `TRAPE a b c d`, `GAUSS mean sd`,
  `GBELL a b mean`, `SIGM gain center`, `DSIGM g1 c1 g2 c2`, and fuzzylite's
  class names with fuzzylite's parameters (`Triangle 0 1 2`);
- METHOD COG, COGS, COGSS, COA, MM, LM, RM; ACCU in DEFUZZIFY (fuzzylite) or in
  the RULEBLOCK (the standard, for the outputs its rules conclude); AND, OR,
  ACT; `DEFAULT := v [| NC]`; `LOCK : PREVIOUS | RANGE`; `RANGE := (lo .. hi)`;
- AND without OR means OR is its dual (MIN gives MAX, PROD gives ASUM, ...), and
  the other way round, as jFuzzyLogic reads it;
- settings written `KEY : value` or `KEY := value`; keywords in any case;
  comments `(* *)`, `/* */`, `//` and `#`.

An input or output without RANGE gets the span of its terms' parameters
(with a warning): the standard gives none. The writer writes the same layout
fuzzylite does (terms by fuzzylite class name, points and singletons as the
standard has them), with upper-case keywords.
"""

from __future__ import annotations

import math
import re
from typing import Dict, List, Optional, Tuple

from ..errors import FzError, SourceMap
from ..numbers import format_number
from . import model as m
from .from_ir import (Dropped, _props, origin_span, unsupported_activation,
                      variable_limits)
from .model import Pos
from .rules import RuleSyntaxError, parse_number, parse_rule, print_rule

TNORM = {"MIN": "Minimum", "PROD": "AlgebraicProduct", "BDIF": "BoundedDifference",
         "DPROD": "DrasticProduct", "EPROD": "EinsteinProduct", "HPROD": "HamacherProduct",
         "NMIN": "NilpotentMinimum"}
SNORM = {"MAX": "Maximum", "ASUM": "AlgebraicSum", "PROBOR": "AlgebraicSum",
         "BSUM": "BoundedSum", "NSUM": "NormalizedSum", "DSUM": "DrasticSum",
         "ESUM": "EinsteinSum", "HSUM": "HamacherSum", "NMAX": "NilpotentMaximum",
         "SUM": "UnboundedSum"}
METHOD = {"COG": "Centroid", "COA": "Bisector", "MM": "MeanOfMaximum",
          "LM": "SmallestOfMaximum", "RM": "LargestOfMaximum", "COGS": "WeightedAverage",
          "COGSS": "WeightedSum"}
# jFuzzyLogic kinds: (fuzzylite class, FCL order -> fuzzylite order)
JFL = {"TRIAN": ("Triangle", (0, 1, 2)), "TRAPE": ("Trapezoid", (0, 1, 2, 3)),
       "GAUSS": ("Gaussian", (0, 1)), "GBELL": ("Bell", (2, 0, 1)),
       "SIGM": ("Sigmoid", (1, 0)), "DSIGM": ("SigmoidDifference", (1, 0, 2, 3)),
       "SINGLETON": ("Constant", (0,))}
_ACCU = {v: k for k, v in SNORM.items() if k != "PROBOR"}
DUAL = {"Minimum": "Maximum", "AlgebraicProduct": "AlgebraicSum",
        "BoundedDifference": "BoundedSum", "DrasticProduct": "DrasticSum",
        "EinsteinProduct": "EinsteinSum", "HamacherProduct": "HamacherSum",
        "NilpotentMinimum": "NilpotentMaximum"}
SECTIONS = ("VAR_INPUT", "VAR_OUTPUT", "FUZZIFY", "DEFUZZIFY", "RULEBLOCK")
KEYWORDS = frozenset(
    "FUNCTION_BLOCK END_FUNCTION_BLOCK VAR_INPUT VAR_OUTPUT END_VAR FUZZIFY END_FUZZIFY "
    "DEFUZZIFY END_DEFUZZIFY RULEBLOCK END_RULEBLOCK TERM RANGE METHOD ACCU DEFAULT LOCK "
    "ENABLED AND OR ACT RULE IF THEN IS NOT WITH REAL NC VERY SOMEWHAT EXTREMELY SELDOM "
    "ANY".split())
_TOK = re.compile(r"\s*(?:(:=|\.\.|[:;(),|])"
                  r"|([+-]?(?:\d+(?:\.(?!\.)\d*)?|\.\d+)(?:[eE][+-]?\d+)?(?!\w)"
                  r"|(?i:[+-]?(?:inf|nan))(?!\w))|([A-Za-z_]\w*)|(\S))")


def _blank_comments(text: str) -> str:
    """Comments as spaces (line breaks kept), so offsets stay where they were."""
    def blank(mt):
        return re.sub(r"[^\n]", " ", mt.group())
    return re.sub(r"\(\*.*?\*\)|/\*.*?\*/|//[^\n]*|#[^\n]*", blank, text, flags=re.S)


class _Reader:
    def __init__(self, text: str, path: str):
        self.smap = SourceMap(text, path)
        self.text = _blank_comments(text)
        self.starts = [0] + [i + 1 for i, c in enumerate(self.text) if c == "\n"]
        self.toks: List[Tuple[str, str, int]] = []  # (kind, text, offset)
        for mt in _TOK.finditer(self.text):
            kind = "p" if mt.group(1) else "n" if mt.group(2) else "w" if mt.group(3) else "x"
            if kind == "x" and not mt.group(4):
                continue
            val = mt.group(1) or mt.group(2) or mt.group(3) or mt.group(4)
            self.toks.append((kind, val, mt.start(mt.lastindex)))
        self.i = 0
        self.eng = m.Engine(fmt="fcl")
        self.warnings: List[Tuple[str, Pos]] = []
        self.singletons: List[m.Term] = []  # terms written as a bare number or SINGLETON

    # ------------------------------------------------------------ tokens
    def pos_of(self, off: int, width: int = 1) -> Pos:
        import bisect
        line = bisect.bisect_right(self.starts, off)
        return Pos(line, off - self.starts[line - 1] + 1, width)

    def pos(self) -> Pos:
        if self.i < len(self.toks):
            k, v, off = self.toks[self.i]
            return self.pos_of(off, len(v))
        return self.pos_of(len(self.text.rstrip()))

    def peek(self) -> Optional[str]:
        return self.toks[self.i][1] if self.i < len(self.toks) else None

    def word(self) -> Optional[str]:
        t = self.peek()
        return t.upper() if t is not None and self.toks[self.i][0] == "w" else None

    def fail(self, msg: str, pos: Optional[Pos] = None, hint: Optional[str] = None) -> FzError:
        pos = pos or self.pos()
        return self.smap.error(msg, line=pos.line, col=pos.col, width=pos.width, hint=hint)

    def found(self) -> str:
        t = self.peek()
        return "the end of the file" if t is None else f"'{t}'"

    def take(self) -> str:
        if self.i >= len(self.toks):
            raise self.fail("unexpected end of the file")
        self.i += 1
        return self.toks[self.i - 1][1]

    def expect(self, token: str) -> None:
        if self.peek() != token:
            raise self.fail(f"expected '{token}', found {self.found()}")
        self.i += 1

    def assign(self) -> None:
        if self.peek() not in (":", ":="):
            raise self.fail(f"expected ':' or ':=', found {self.found()}")
        self.i += 1

    def end(self) -> None:
        if self.peek() == ";":
            self.i += 1

    def name(self, what: str) -> Tuple[str, Pos]:
        if self.i >= len(self.toks) or self.toks[self.i][0] != "w":
            raise self.fail(f"expected {what}, found {self.found()}")
        p = self.pos()
        return self.take(), p

    def number(self) -> float:
        t = self.peek()
        x = parse_number(t) if t is not None else None
        if x is None:
            raise self.fail(f"expected a number, found {self.found()}")
        self.i += 1
        return x

    def same_line(self) -> bool:
        """The next token is on the line of the one before (block names)."""
        if self.i >= len(self.toks) or self.i == 0:
            return False
        return "\n" not in self.text[self.toks[self.i - 1][2]:self.toks[self.i][2]]

    # ------------------------------------------------------------ file
    def read(self) -> m.Engine:
        if self.word() != "FUNCTION_BLOCK":
            raise self.fail(f"expected FUNCTION_BLOCK, found {self.found()}")
        self.eng.pos = self.pos()
        self.take()
        words = []
        while self.same_line() and self.word() is not None:
            words.append(self.take())
        self.eng.name = " ".join(words)
        while True:
            w = self.word()
            if w is None and self.peek() is None:
                break
            if w == "END_FUNCTION_BLOCK":
                self.take()
                if self.peek() is not None:
                    raise self.fail("one FUNCTION_BLOCK per file: fzc makes one system of it")
                break
            if w not in SECTIONS:
                raise self.fail(f"expected a section ({', '.join(SECTIONS)}) or "
                                f"END_FUNCTION_BLOCK, found {self.found()}")
            getattr(self, w.lower())()
        self.finish()
        return self.eng

    def var_input(self, role: str = "input") -> None:
        self.take()
        while self.word() != "END_VAR":
            name, p = self.name("a variable name or END_VAR")
            self.expect(":")
            self.name("a type (REAL)")
            self.end()
            v = m.Variable(name, role, pos=p)
            if self.eng.variable(name) is not None:
                raise self.fail(f"'{name}' is declared twice", p)
            (self.eng.inputs if role == "input" else self.eng.outputs).append(v)
        self.take()

    def var_output(self) -> None:
        self.var_input("output")

    def _var(self, role: str) -> m.Variable:
        self.take()
        name, p = self.name("a variable name")
        v = self.eng.variable(name)
        if v is None or v.role != role:
            raise self.fail(f"'{name}' is not declared in VAR_{role.upper()}", p)
        return v

    def fuzzify(self, role: str = "input") -> None:
        start = self.pos()
        v = self._var(role)
        end = "END_FUZZIFY" if role == "input" else "END_DEFUZZIFY"
        while self.word() != end:
            self.unclosed(end[4:], start)
            key, kp = self.name(f"TERM, RANGE, ... or {end}")
            key = key.upper()
            v.where[key.lower()] = kp
            if key == "TERM":
                v.terms.append(self.term())
            elif key == "RANGE":
                self.assign()
                self.expect("(")
                v.lo = self.number()
                self.expect("..")
                v.hi = self.number()
                self.expect(")")
            elif key == "ENABLED":
                self.assign()
                v.enabled = self.boolean()
            elif role == "output" and key == "METHOD":
                self.assign()
                w, wp = self.name("a defuzzification method")
                if w.upper() not in METHOD and w.upper() != "NONE":
                    raise self.fail(f"unknown METHOD '{w}'", wp, hint=", ".join(METHOD))
                v.defuzzifier = METHOD.get(w.upper())
                v.where["defuzzifier"] = kp
            elif role == "output" and key == "ACCU":
                self.assign()
                v.aggregation = self.norm(SNORM, "ACCU")
                v.where["aggregation"] = kp
            elif role == "output" and key == "DEFAULT":
                self.assign()
                if self.word() == "NC":
                    self.take()
                    v.lock_previous = True
                else:
                    v.default = self.number()
                    if self.peek() == "|":
                        self.take()
                        if self.word() != "NC":
                            raise self.fail(f"expected NC, found {self.found()}")
                        self.take()
                        v.lock_previous = True
                v.where["lock-previous"] = kp
            elif role == "output" and key == "LOCK":
                self.assign()
                flags = [self.name("PREVIOUS or RANGE")[0].upper()]
                while self.peek() == "|":
                    self.take()
                    flags.append(self.name("PREVIOUS or RANGE")[0].upper())
                if not set(flags) <= {"PREVIOUS", "RANGE"}:
                    raise self.fail("LOCK takes PREVIOUS and/or RANGE", kp)
                v.lock_previous = v.lock_previous or "PREVIOUS" in flags
                v.lock_range = "RANGE" in flags
                v.where["lock-previous"] = kp
            else:
                raise self.fail(f"'{key}' does not belong in {'DE' if role == 'output' else ''}"
                                f"FUZZIFY", kp)
            self.end()
        self.take()

    def unclosed(self, section: str, start: Pos) -> None:
        """At the end of the file, or at another section's keyword, the section
        that began at `start` lacks its END_ keyword."""
        w = self.word()
        if self.peek() is None or w in SECTIONS or (w or "").startswith("END_"):
            raise self.fail(f"expected END_{section} before {self.found()}",
                            hint=f"the {section} that begins on line {start.line} is not "
                                 f"closed")

    def defuzzify(self) -> None:
        self.fuzzify("output")

    def boolean(self) -> bool:
        w = self.word()
        if w not in ("TRUE", "FALSE"):
            raise self.fail(f"expected TRUE or FALSE, found {self.found()}")
        self.take()
        return w == "TRUE"

    def norm(self, table: Dict[str, str], what: str) -> Optional[str]:
        w, p = self.name(f"a {what} operator")
        if w.upper() == "NONE":
            return None
        if w.upper() not in table:
            raise self.fail(f"unknown {what} operator '{w}'", p, hint=", ".join(table))
        return table[w.upper()]

    def term(self) -> m.Term:
        name, p = self.name("a term name")
        self.assign()
        t = m.Term(name, "", pos=p)
        if self.peek() == "(":
            vals = []
            while self.peek() == "(":
                self.take()
                vals.append(self.number())
                self.expect(",")
                vals.append(self.number())
                self.expect(")")
            t.kind, t.params = "Discrete", vals
            return t
        if self.peek() is not None and self.toks[self.i][0] == "n":
            t.kind, t.params = "Constant", [self.number()]
            self.singletons.append(t)
            return t
        kind, kp = self.name("a term kind, a number or points")
        vals = []
        while self.peek() not in (";", None) and self.toks[self.i][0] == "n":
            vals.append(self.number())
        if kind.upper() in JFL:
            cls, order = JFL[kind.upper()]
            if len(vals) != len(order):
                raise self.fail(f"{kind.upper()} takes {len(order)} parameters, found "
                                f"{len(vals)}", kp)
            t.kind, t.params = cls, [vals[i] for i in order]
            if kind.upper() == "SINGLETON":
                self.singletons.append(t)
            return t
        cls = next((c for c in m.TERM_KINDS if c == kind or c.upper() == kind.upper()), None)
        if cls is None or cls == "Function":
            raise self.fail(f"unknown term kind '{kind}'", kp,
                            hint="points (x, y) ..., a number, TRIAN, TRAPE, GAUSS, GBELL, "
                                 "SIGM, DSIGM, SINGLETON or a fuzzylite term class")
        vals, t.height, n = m.split_height(cls, vals)
        if n > 0 and len(vals) != n:
            raise self.fail(f"{cls} takes {n} parameters, found {len(vals)}", kp)
        t.kind, t.params = cls, vals
        return t

    def ruleblock(self) -> None:
        p = self.pos()
        self.take()
        b = m.RuleBlock(pos=p)
        if self.same_line() and self.word() is not None and self.word() not in (
                "AND", "OR", "ACT", "ACCU", "RULE", "END_RULEBLOCK", "ENABLED"):
            b.name = self.take()
        while self.word() != "END_RULEBLOCK":
            self.unclosed("RULEBLOCK", p)
            key, kp = self.name("AND, OR, ACT, ACCU, RULE or END_RULEBLOCK")
            key = key.upper()
            if key == "RULE":
                b.rules.append(self.rule(kp))
                continue
            self.assign()
            if key == "AND":
                b.conjunction, b.where["conjunction"] = self.norm(TNORM, "AND"), kp
            elif key == "OR":
                b.disjunction, b.where["disjunction"] = self.norm(SNORM, "OR"), kp
            elif key == "ACT":
                b.implication, b.where["implication"] = self.norm(TNORM, "ACT"), kp
            elif key == "ACCU":
                b.aggregation, b.where["aggregation"] = self.norm(SNORM, "ACCU"), kp
            elif key == "ENABLED":
                b.enabled = self.boolean()
            else:
                raise self.fail(f"'{key}' does not belong in a RULEBLOCK", kp)
            self.end()
        self.take()
        self.eng.blocks.append(b)

    def rule(self, kp: Pos) -> m.Rule:
        label = None
        if self.peek() not in (":",):
            label = self.take()
        self.expect(":")
        if self.i >= len(self.toks):
            raise self.fail("expected the rule after 'RULE ... :'")
        start = self.toks[self.i][2]
        while self.peek() is not None and self.peek() != ";" and self.word() not in (
                "RULE", "END_RULEBLOCK"):
            self.i += 1
        stop = self.toks[self.i][2] if self.i < len(self.toks) else len(self.text)
        self.end()
        try:
            r = parse_rule(self.text[start:stop], 0, 0, upper=True,
                           locate=lambda off: self.pos_of(start + off))
        except RuleSyntaxError as e:
            raise self.fail(e.message, e.pos)
        r.label = label
        r.pos = kp
        return r

    # ------------------------------------------------------------ finishing
    def finish(self) -> None:
        for b in self.eng.blocks:  # AND alone implies its dual OR (jFuzzyLogic), and back
            if "conjunction" in b.where and "disjunction" not in b.where and b.conjunction:
                b.disjunction = DUAL[b.conjunction]
            if "disjunction" in b.where and "conjunction" not in b.where and b.disjunction \
                    and b.disjunction in DUAL.values():
                b.conjunction = {v: k for k, v in DUAL.items()}[b.disjunction]
        told: set = set()  # outputs warned of
        source: Dict[int, m.RuleBlock] = {}  # output -> the block whose ACCU it took
        for b in self.eng.blocks:  # the standard's ACCU: for what the block concludes
            if b.aggregation is None:
                continue
            for r in b.rules:
                for c in r.consequents:
                    o = self.eng.variable(c.var)
                    if o is None or o.role != "output":
                        continue
                    if o.aggregation is None:
                        o.aggregation = b.aggregation
                        o.where["aggregation"] = b.at("aggregation")
                        source[id(o)] = b
                    elif o.aggregation != b.aggregation and id(o) not in told:
                        told.add(id(o))
                        first = source.get(id(o))
                        said = (f"RULEBLOCK {first.name}'s" if first is not None
                                else "its DEFUZZIFY's")
                        self.warnings.append((
                            f"'{o.name}' aggregates by {said} ACCU {_ACCU[o.aggregation]}; "
                            f"the ACCU {_ACCU[b.aggregation]} of RULEBLOCK {b.name} is not "
                            f"used (an output has one ACCU)", b.at("aggregation")))
        self.mamdani_defaults()
        self.resolve_singletons()
        for v in self.eng.inputs + self.eng.outputs:
            if "range" not in v.where:
                self.guess_range(v)

    def mamdani_defaults(self) -> None:
        """A block without ACT that concludes an output with an integral METHOD
        implies with MIN, and such an output without ACCU aggregates with MAX:
        jFuzzyLogic's defaults (the standard gives none; fuzzylite would have none)."""
        integral = {o.name for o in self.eng.outputs if o.defuzzifier in m.INTEGRAL}
        for b in self.eng.blocks:
            if "implication" not in b.where and b.implication is None and any(
                    c.var in integral for r in b.rules for c in r.consequents):
                b.implication = "Minimum"
                self.warnings.append((f"RULEBLOCK {b.name or '(unnamed)'} has no ACT: MIN, "
                                      f"jFuzzyLogic's default", b.pos))
        for o in self.eng.outputs:
            if o.name in integral and o.aggregation is None and "aggregation" not in o.where:
                o.aggregation = "Maximum"
                self.warnings.append((f"'{o.name}' has no ACCU: MAX, jFuzzyLogic's default",
                                      o.pos))

    def resolve_singletons(self) -> None:
        """A singleton (`TERM t := 5;`) is 1 at its point and 0 elsewhere (IEC 61131-7,
        jFuzzyLogic): on an input, Rectangle(5, 5); on an output that COGS or COGSS
        defuzzifies, the point a rule's degree weighs (a TSK constant). An integral
        METHOD (COG, COA, MM, LM, RM) has no area to take from a singleton: an error.
        (fuzzylite reads a number as a constant membership everywhere; its Constant
        class, `TERM t := Constant 0.5;`, still says that.)"""
        ids = {id(t) for t in self.singletons}
        for v in self.eng.inputs + self.eng.outputs:
            for t in v.terms:
                if id(t) not in ids:
                    continue
                if v.role == "input":
                    t.kind, t.params = "Rectangle", [t.params[0], t.params[0]]
                elif v.defuzzifier in m.INTEGRAL:
                    method = {c: k for k, c in METHOD.items()}[v.defuzzifier]
                    raise self.fail(
                        f"'{t.name}' of '{v.name}' is a singleton, which METHOD {method} "
                        f"cannot defuzzify (a singleton has no area)", t.pos,
                        hint="METHOD : COGS takes singletons; a constant membership "
                             "everywhere (fuzzylite's) is written 'Constant 0.5'")

    def guess_range(self, v: m.Variable) -> None:
        xs: List[float] = []
        for t in v.terms:
            if t.kind == "Discrete":
                xs += t.params[0::2]
            elif t.kind in ("Gaussian", "Bell", "Cosine", "Spike"):
                xs += [t.params[0] - abs(t.params[1]) * 3, t.params[0] + abs(t.params[1]) * 3]
            elif t.kind == "GaussianProduct":
                xs += [t.params[0] - 3 * abs(t.params[1]), t.params[2] + 3 * abs(t.params[3])]
            elif t.kind in ("Linear", "Function"):
                continue
            elif t.kind in ("Sigmoid",):
                xs.append(t.params[0])
            else:
                xs += [x for x in t.params if math.isfinite(x)]
        xs = [x for x in xs if math.isfinite(x)]
        if len(xs) >= 1 and min(xs) < max(xs):
            v.lo, v.hi = min(xs), max(xs)
            self.warnings.append((f"'{v.name}' has no RANGE: [{format_number(v.lo)}, "
                                  f"{format_number(v.hi)}], the span of its terms", v.pos))
        elif len(xs) >= 1:
            v.lo, v.hi = min(xs) - 1, min(xs) + 1
            self.warnings.append((f"'{v.name}' has no RANGE: [{format_number(v.lo)}, "
                                  f"{format_number(v.hi)}] around its terms", v.pos))


def read_fcl(text: str, path: str = "<string>") -> m.Engine:
    """FCL text -> Engine (raises FzError at path:line:col)."""
    r = _Reader(text, path)
    eng = r.read()
    eng.notes = r.warnings
    return eng


# ---------------------------------------------------------------- writing


def _n(x: float) -> str:
    return format_number(x)


def limits(eng: m.Engine) -> List[Dropped]:
    """What FCL cannot carry; each is removed from `eng` and returned."""
    out = variable_limits(eng, "an FCL file", "FCL", "LOCK") + unsupported_activation(eng, "FCL")
    gone = set()
    for v in eng.inputs + eng.outputs:
        for t in [t for t in v.terms if t.kind == "Function"]:
            out.append(Dropped(f"the formula term '{t.name}' of '{v.name}' (FCL has "
                               f"no formulas)", origin_span(v)))
            v.terms.remove(t)
            gone.add((v.name, t.name))
        if v.weighted_type != "TakagiSugeno":
            continue
        for t in [t for t in v.terms if t.kind not in ("Constant", "Linear")]:
            # COGS is fuzzylite's Automatic: over such a term, Tsukamoto's inverse
            out.append(Dropped(f"the membership term '{t.name}' of the TSK output "
                               f"'{v.name}' (FCL's COGS takes singletons and Linear)",
                               origin_span(v)))
            v.terms.remove(t)
            gone.add((v.name, t.name))
    if gone:  # a rule naming a dropped term would not read back: it goes too
        for b in eng.blocks:
            for r in list(b.rules):
                used = _props(r.antecedent) + list(r.consequents)
                hit = sorted({f"{p.var} is {p.term}" for p in used if (p.var, p.term) in gone})
                if hit:
                    out.append(Dropped(f"a rule that uses {', '.join(hit)}",
                                       origin_span(r)))
                    b.rules.remove(r)
    return out


def _term(t: m.Term, v: m.Variable) -> str:
    if t.kind == "Constant":  # a singleton where COGS takes it; else fuzzylite's class
        return _n(t.params[0]) if v.defuzzifier in m.WEIGHTED else f"Constant {_n(t.params[0])}"
    if t.kind == "Discrete" and t.height == 1.0:
        return " ".join(f"({_n(x)}, {_n(y)})" for x, y in zip(t.params[0::2], t.params[1::2]))
    vals = list(t.params) + ([] if t.height == 1.0 else [t.height])
    return f"{t.kind} {' '.join(_n(x) for x in vals)}"


def _label(r: m.Rule, k: int) -> str:
    lab = r.label or str(k)
    return lab if re.fullmatch(r"\w+", lab) else str(k)


def write_fcl(eng: m.Engine) -> str:
    """Engine -> FCL text (after `limits`)."""
    inv_t = {v: k for k, v in TNORM.items()}
    inv_s = {v: k for k, v in SNORM.items() if k != "PROBOR"}
    inv_m = {v: k for k, v in METHOD.items()}
    out = [f"FUNCTION_BLOCK {eng.name}", "", "VAR_INPUT"]
    out += [f"  {v.name} : REAL;" for v in eng.inputs]
    out += ["END_VAR", "", "VAR_OUTPUT"]
    out += [f"  {v.name} : REAL;" for v in eng.outputs]
    out += ["END_VAR", ""]
    for v in eng.inputs:
        out += [f"FUZZIFY {v.name}", f"  RANGE := ({_n(v.lo)} .. {_n(v.hi)});"]
        out += [] if v.enabled else ["  ENABLED : FALSE;"]  # fuzzylite's
        out += [f"  TERM {t.name} := {_term(t, v)};" for t in v.terms]
        out += ["END_FUZZIFY", ""]
    for v in eng.outputs:
        out += [f"DEFUZZIFY {v.name}", f"  RANGE := ({_n(v.lo)} .. {_n(v.hi)});"]
        out += [] if v.enabled else ["  ENABLED : FALSE;"]
        out += [f"  TERM {t.name} := {_term(t, v)};" for t in v.terms]
        out.append(f"  METHOD : {inv_m.get(v.defuzzifier, 'NONE')};")
        if v.aggregation:
            out.append(f"  ACCU : {inv_s[v.aggregation]};")
        out.append(f"  DEFAULT := {_n(v.default)}{' | NC' if v.lock_previous else ''};")
        if v.lock_range:
            out.append("  LOCK : RANGE;")
        out += ["END_DEFUZZIFY", ""]
    k = 0
    for b in eng.blocks:
        out.append(f"RULEBLOCK {b.name}".rstrip())
        out += [] if b.enabled else ["  ENABLED : FALSE;"]
        for key, val, table in (("AND", b.conjunction, inv_t), ("OR", b.disjunction, inv_s),
                                ("ACT", b.implication, inv_t)):
            if val:
                out.append(f"  {key} : {table[val]};")
        for r in b.rules:
            k += 1
            out.append(f"  RULE {_label(r, k)} : {print_rule(r, str.upper, _n)};")
        out += ["END_RULEBLOCK", ""]
    out.append("END_FUNCTION_BLOCK")
    return "\n".join(out) + "\n"
