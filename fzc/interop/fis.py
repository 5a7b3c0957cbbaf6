"""MATLAB Fuzzy Logic Toolbox `.fis` text <-> the engine model (model.py).

Read as fuzzylite's FisImporter reads it (so a `.fis` file gives the
results fuzzylite gives for it) but for a negated Mamdani conclusion, read as
MATLAB reads it (the complement of the output's set: `y is not a` with the
hedges on the term's membership, where fuzzylite hedges the rule's degree), for both `mamfis` (Type='mamdani') and
`sugfis` (Type='sugeno') files, with rules in any of MATLAB's encodings:

    1 1, 1 (1) : 2                                    indexed (writefis)
    If (service is poor) or (food is rancid) then (tip is cheap) (1)   verbose
    service==poor | food~=rancid => tip=cheap (1)     symbolic

In the indexed form a negative index is `not`, 0 leaves the variable out, and
fuzzylite's fractions are hedges (.05 somewhat, .2 very, .3 extremely,
.4 very very, .01 seldom, .99 any); the connector is 1 (and) or 2 (or).
MATLAB's MF names map to fuzzylite's terms with MATLAB's parameter order
(gaussmf [sigma mean], gbellmf [a b c], sigmf [a c], dsigmf/psigmf
[a1 c1 a2 c2]); fuzzylite's own names (rampmf, ...) and class names are read
too. Differences from MATLAB's own evaluation, which follows other rules:
docs/interop.md.
"""

from __future__ import annotations

import math
import re
from typing import Dict, List, Optional, Tuple

from ..errors import FzError, SourceMap
from ..numbers import format_number
from . import model as m
from .fll import as_identifier
from .from_ir import (Dropped, _ops, _props, origin_span, unsupported_activation,
                      variable_limits)
from .model import Pos
from .rules import RuleSyntaxError, parse_number, parse_rule

# MATLAB / fuzzylite FIS names -> fuzzylite class, and how to reorder params
MF = {
    "trimf": "Triangle", "trapmf": "Trapezoid", "gaussmf": "Gaussian",
    "gauss2mf": "GaussianProduct", "gbellmf": "Bell", "sigmf": "Sigmoid",
    "dsigmf": "SigmoidDifference", "psigmf": "SigmoidProduct", "pimf": "PiShape",
    "smf": "SShape", "zmf": "ZShape", "constant": "Constant", "linear": "Linear",
    "binarymf": "Binary", "concavemf": "Concave", "cosinemf": "Cosine",
    "discretemf": "Discrete", "rampmf": "Ramp", "rectmf": "Rectangle", "spikemf": "Spike",
    "function": "Function",
}
# FIS order -> fuzzylite order (indices into the FIS parameter list)
REORDER = {"gbellmf": (2, 0, 1), "gaussmf": (1, 0), "gauss2mf": (1, 0, 3, 2), "sigmf": (1, 0),
           "dsigmf": (1, 0, 2, 3), "psigmf": (1, 0, 2, 3)}
TNORM = {"min": "Minimum", "prod": "AlgebraicProduct", "bounded_difference": "BoundedDifference",
         "drastic_product": "DrasticProduct", "einstein_product": "EinsteinProduct",
         "hamacher_product": "HamacherProduct", "nilpotent_minimum": "NilpotentMinimum"}
SNORM = {"max": "Maximum", "probor": "AlgebraicSum", "bounded_sum": "BoundedSum",
         "normalized_sum": "NormalizedSum", "drastic_sum": "DrasticSum",
         "einstein_sum": "EinsteinSum", "hamacher_sum": "HamacherSum",
         "nilpotent_maximum": "NilpotentMaximum", "sum": "UnboundedSum"}
DEFUZZ = {"centroid": "Centroid", "bisector": "Bisector", "lom": "LargestOfMaximum",
          "mom": "MeanOfMaximum", "som": "SmallestOfMaximum", "wtaver": "WeightedAverage",
          "wtsum": "WeightedSum"}
# MATLAB's methods where a file leaves them out (mamfis, sugfis; a sugfis's
# implication and aggregation play no part)
MATLAB_DEFAULTS = {
    "mamdani": {"AndMethod": "min", "OrMethod": "max", "ImpMethod": "min", "AggMethod": "max",
                "DefuzzMethod": "centroid"},
    "sugeno": {"AndMethod": "prod", "OrMethod": "probor", "DefuzzMethod": "wtaver"}}
HEDGE_CODE = {(): 0.0, ("seldom",): 0.01, ("somewhat",): 0.05, ("very",): 0.2,
              ("extremely",): 0.3, ("very", "very"): 0.4, ("any",): 0.99}
# the symbolic rule form's signs, as words
SYMBOLS = {"~=": " is not ", "==": " is ", "=>": " then ", "&": " and ", "|": " or ",
           "=": " is ", ",": " and "}
IGNORED = ("Version", "NumInputs", "NumOutputs", "NumRules", "NumMFs",
           "DisableStructuralChecks")


class _Reader:
    def __init__(self, text: str, path: str):
        self.smap = SourceMap(text, path)
        self.eng = m.Engine(fmt="fis")
        self.methods: Dict[str, Tuple[str, Pos]] = {}
        self.kind = "mamdani"
        self.rule_lines: List[Tuple[str, Pos]] = []
        self.system_pos = Pos(1, 1)  # the [System] line

    def fail(self, msg: str, pos: Pos, hint: Optional[str] = None) -> FzError:
        return self.smap.error(msg, line=pos.line, col=pos.col, width=pos.width, hint=hint)

    def read(self, text: str) -> m.Engine:
        section = None
        var: Optional[m.Variable] = None
        for n, raw in enumerate(text.split("\n"), start=1):
            line = _uncommented(raw.rstrip("\r"))
            if not line.strip() or line.strip().startswith("%"):
                continue
            col = len(line) - len(line.lstrip()) + 1
            body = line.strip()
            pos = Pos(n, col, len(body))
            head = re.fullmatch(r"\[(System|Input\d+|Output\d+|Rules)\]", body)
            if head:
                section = head.group(1)
                if section == "System":
                    self.system_pos = pos
                var = None
                if section.startswith(("Input", "Output")):
                    role = "input" if section.startswith("Input") else "output"
                    var = m.Variable("", role, pos=pos)
                    (self.eng.inputs if role == "input" else self.eng.outputs).append(var)
                    if self.kind == "sugeno" and role == "output":
                        var.defuzzifier = "WeightedAverage"
                continue
            if section is None:
                raise self.fail("a line before any [section]", pos,
                                hint="a .fis file begins with [System]")
            if section == "Rules":
                self.rule_lines.append((body, pos))
                continue
            if "=" not in body:
                raise self.fail(f"expected 'Key=value', found '{body}'", pos)
            key, value = (x.strip() for x in body.split("=", 1))
            vpos = Pos(n, col + body.index("=") + 1 + (len(body.split("=", 1)[1])
                                                       - len(body.split("=", 1)[1].lstrip())),
                       max(1, len(value)))
            if section == "System":
                self.system_key(key, value.replace("'", ""), Pos(n, col, len(key)), vpos)
            else:
                self.var_key(var, key, value, Pos(n, col, len(key)), vpos)
        self.finish()
        return self.eng

    # ------------------------------------------------------------ keys
    def system_key(self, key: str, value: str, kpos: Pos, vpos: Pos) -> None:
        if key == "Name":
            self.eng.name = value
            self.eng.pos = kpos
        elif key == "Type":
            if value.lower() not in ("mamdani", "sugeno"):
                raise self.fail(f"Type is 'mamdani' or 'sugeno', not '{value}'", vpos)
            self.kind = value.lower()
        elif key in ("AndMethod", "OrMethod", "ImpMethod", "AggMethod", "DefuzzMethod"):
            self.methods[key] = (value, vpos)
        elif key not in IGNORED:
            raise self.fail(f"unknown key '{key}' in [System]", kpos)

    def var_key(self, v: m.Variable, key: str, value: str, kpos: Pos, vpos: Pos) -> None:
        v.where[key] = kpos
        if key == "Name":  # fuzzylite's FisImporter makes names identifiers
            v.name = as_identifier(value.replace("'", ""))
            v.pos = kpos
        elif key == "Range":
            parts = value.strip("[]").split()
            nums = [parse_number(x) for x in parts]
            if len(nums) != 2 or None in nums or not value.startswith("[") \
                    or not value.endswith("]"):
                raise self.fail(f"expected a range '[lo hi]', found '{value}'", vpos)
            v.lo, v.hi = nums
            v.where["range"] = vpos
        elif re.fullmatch(r"MF\d+", key):
            v.terms.append(self.term(value, vpos))
        elif key in ("Enabled", "LockRange", "LockPrevious") and (
                v.role == "output" or key == "Enabled"):
            x = parse_number(value)
            if x is None:
                raise self.fail(f"{key} is 0 or 1, not '{value}'", vpos)
            setattr(v, {"Enabled": "enabled", "LockRange": "lock_range",
                        "LockPrevious": "lock_previous"}[key], x == 1.0)
        elif key == "Default" and v.role == "output":
            x = parse_number(value)
            if x is None:
                raise self.fail(f"Default is a number, not '{value}'", vpos)
            v.default = x
        elif key not in IGNORED:
            section = "Input" if v.role == "input" else "Output"
            raise self.fail(f"unknown key '{key}' in [{section}]", kpos)

    def term(self, value: str, pos: Pos) -> m.Term:
        mt = re.fullmatch(r"'?([^':]*)'?\s*:\s*'?([A-Za-z_]\w*)'?\s*,\s*\[(.*)\]\s*", value)
        if not mt:
            raise self.fail("expected an MF as 'name':'type',[params]", pos)
        name, kind, params = mt.group(1).strip(), mt.group(2), mt.group(3)
        cls = MF.get(kind, kind)
        if cls not in m.TERM_KINDS:
            raise self.fail(f"unknown membership function type '{kind}'", pos,
                            hint=f"one of {', '.join(MF)}")
        t = m.Term(as_identifier(name), cls, pos=pos)
        if cls == "Function":
            t.formula = params.strip()
            return t
        vals = [parse_number(x) for x in params.replace(",", " ").split()]
        if None in vals:
            raise self.fail(f"MF parameters are numbers, found '[{params}]'", pos)
        order = REORDER.get(kind)
        if order and len(vals) >= len(order):
            vals = [vals[i] for i in order] + vals[len(order):]
        vals, t.height, n = m.split_height(cls, vals)
        if n > 0 and len(vals) != n:
            raise self.fail(f"'{kind}' takes {n} parameters, found {len(vals)}", pos)
        t.params = vals
        return t

    # ------------------------------------------------------------ finishing
    def method(self, key: str, table: Dict[str, str]) -> Optional[str]:
        if key not in self.methods:
            return None
        value, pos = self.methods[key]
        if value == "" or value == "none":
            return None
        got = table.get(value, value)
        if got not in table.values():
            raise self.fail(f"unknown {key} '{value}'", pos, hint=f"one of {', '.join(table)}")
        return got

    def finish(self) -> None:
        eng = self.eng
        # a method not written is MATLAB's default (fuzzylite would have none)
        defaults = MATLAB_DEFAULTS[self.kind]
        missing = [k for k in defaults if k not in self.methods]
        if missing:
            eng.notes.append((f"no {', '.join(missing)}: MATLAB's default"
                              f"{'s' if len(missing) > 1 else ''} for a "
                              f"{'mamfis' if self.kind == 'mamdani' else 'sugfis'}, "
                              + ", ".join(f"'{defaults[k]}'" for k in missing),
                              self.system_pos))
        for k in missing:
            self.methods[k] = (defaults[k], self.system_pos)
        conj = self.method("AndMethod", TNORM)
        disj = self.method("OrMethod", SNORM)
        imp = self.method("ImpMethod", TNORM)
        agg = self.method("AggMethod", SNORM)
        defuzz = self.method("DefuzzMethod", DEFUZZ)
        if self.kind == "mamdani" and defuzz in ("WeightedAverage", "WeightedSum"):
            _, vpos = self.methods["DefuzzMethod"]
            raise self.fail(f"a mamdani FIS defuzzifies by 'centroid', 'bisector', 'mom', "
                            f"'som' or 'lom', not '{self.methods['DefuzzMethod'][0]}' (a "
                            f"Sugeno method: Type='sugeno' with constant or linear outputs)",
                            vpos)
        if self.kind == "sugeno" and defuzz not in (None, "WeightedAverage", "WeightedSum"):
            _, vpos = self.methods["DefuzzMethod"]
            raise self.fail(f"a sugeno FIS defuzzifies by 'wtaver' or 'wtsum', not "
                            f"'{self.methods['DefuzzMethod'][0]}' (a Mamdani method: "
                            f"Type='mamdani' with Mamdani output sets)", vpos)
        for o in eng.outputs:
            o.defuzzifier = defuzz or o.defuzzifier
            where = self.methods.get("DefuzzMethod", self.methods.get("AggMethod"))
            o.where.setdefault("defuzzifier", where[1] if where else o.pos)
            if self.kind == "sugeno":
                # MATLAB sums every rule's share; AggMethod plays no part
                o.aggregation, o.weighted_type = None, "TakagiSugeno"
            else:
                o.aggregation = agg
                if "AggMethod" in self.methods:
                    o.where["aggregation"] = self.methods["AggMethod"][1]
        block = m.RuleBlock(conjunction=conj, disjunction=disj,
                            implication=imp if self.kind == "mamdani" else None)
        for key, attr in (("AndMethod", "conjunction"), ("OrMethod", "disjunction"),
                          ("ImpMethod", "implication")):
            if key in self.methods:
                block.where[attr] = self.methods[key][1]
        for text, pos in self.rule_lines:
            block.rules.append(self.rule(text, pos))
        if block.rules:
            eng.blocks.append(block)

    def rule(self, text: str, pos: Pos) -> m.Rule:
        num = re.match(r"\d+\.\s*(?=[Ii][Ff]\b)", text)  # showrule's `1. If (...) ...`
        if num:
            text, pos = text[num.end():], Pos(pos.line, pos.col + num.end(), pos.width)
        try:
            if re.match(r"(?i)if\b", text):
                return _identifiers(self.text_rule(text, pos))
            if "=>" in text:
                return _identifiers(self.symbolic_rule(text, pos))
            return self.indexed_rule(text, pos)
        except RuleSyntaxError as e:
            raise self.fail(e.message, e.pos)

    def _weight(self, text: str, pos: Pos) -> Tuple[str, Optional[float], Pos]:
        """(the rule without its weight, the weight or None for 1, where it is)."""
        mt = re.search(r"\(\s*([^()]*?)\s*\)\s*$", text)
        if not mt:
            return text, None, pos
        w = parse_number(mt.group(1))
        if w is None:
            return text, None, pos
        wpos = Pos(pos.line, pos.col + mt.start(1), max(1, len(mt.group(1))))
        return text[:mt.start()], (None if w == 1.0 else w), wpos

    def text_rule(self, text: str, pos: Pos) -> m.Rule:
        body, w, wpos = self._weight(text, pos)
        mt = re.search(r"(?i)\bthen\b", body)
        if mt:  # `then (tip is cheap)`: drop the parentheses, keep the columns
            body = body[:mt.end()] + body[mt.end():].replace("(", " ").replace(")", " ")
        r = parse_rule(body, pos.line, pos.col, upper=True)
        r.weight, r.weight_pos = w, wpos
        return r

    def symbolic_rule(self, text: str, pos: Pos) -> m.Rule:
        """`a==x & b~=y => z=w, v=u` read as `if a is x and b is not y then z is w and
        v is u`, every place in it mapped back to the file's column."""
        body, w, wpos = self._weight(text, pos)
        parts, where = ["if "], [0, 0, 0]  # where[k]: the body offset of new character k
        i, then = 0, False
        for mt in re.finditer(r"~=|==|=>|&|\||=|,", body):
            tok = mt.group()
            if tok in ("=", ",") and not then:
                continue  # left for the parser to refuse
            then = then or tok == "=>"
            word = SYMBOLS[tok]
            parts += [body[i:mt.start()], word]
            where += list(range(i, mt.start())) + [mt.start()] * len(word)
            i = mt.end()
        parts.append(body[i:])
        where += list(range(i, len(body) + 1))
        try:
            r = parse_rule("".join(parts), pos.line, pos.col, locate=lambda off: Pos(
                pos.line, pos.col + where[min(off, len(where) - 1)]))
        except RuleSyntaxError as e:  # name the sign written, not the word it became
            sign = next((k for k in SYMBOLS if body.startswith(k, e.pos.col - pos.col)), None)
            if sign is not None:
                e.message = e.message.replace(f"'{SYMBOLS[sign].strip()}'", f"'{sign}'")
                e.pos = Pos(e.pos.line, e.pos.col, len(sign))
            raise
        r.weight, r.weight_pos = w, wpos
        return r

    def indexed_rule(self, text: str, pos: Pos) -> m.Rule:
        eng = self.eng
        mt = re.fullmatch(r"([^,]*),([^(]*)\(([^)]*)\)\s*:\s*(\S+)\s*", text)
        if not mt:
            raise RuleSyntaxError("expected a rule 'in1 in2 ..., out1 ... (weight) : 1|2'", pos)
        ins, outs = mt.group(1).split(), mt.group(2).split()
        if len(ins) != len(eng.inputs) or len(outs) != len(eng.outputs):
            raise RuleSyntaxError(f"expected {len(eng.inputs)} input and {len(eng.outputs)} "
                                  f"output codes, found {len(ins)} and {len(outs)}", pos)
        w = parse_number(mt.group(3))
        conn = mt.group(4)
        if w is None or conn not in ("1", "2"):
            raise RuleSyntaxError("the weight is a number and the connector 1 (and) or 2 (or)",
                                  pos)
        props = [p for p in (self.code(c, v, pos) for c, v in zip(ins, eng.inputs)) if p]
        cons = [p for p in (self.code(c, v, pos) for c, v in zip(outs, eng.outputs)) if p]
        if not props or not cons:
            raise RuleSyntaxError("a rule needs at least one input and one output code", pos)
        node: m.Node = props[0]
        for p in props[1:]:
            node = m.Op("and" if conn == "1" else "or", node, p, pos)
        g = mt.group(3)
        wpos = Pos(pos.line, pos.col + mt.start(3) + len(g) - len(g.lstrip()),
                   max(1, len(g.strip())))
        return m.Rule(node, cons, None if w == 1.0 else w, pos, wpos)

    def code(self, text: str, v: m.Variable, pos: Pos) -> Optional[m.Prop]:
        x = parse_number(text)
        if x is None or not math.isfinite(x) or abs(x) > 1e9:
            raise RuleSyntaxError(f"a rule code is a term number, not '{text}'", pos)
        if x == 0:
            return None
        k = int(math.floor(abs(x)))
        frac = round(abs(x) - k, 6)
        hedges = next((h for h, c in HEDGE_CODE.items() if abs(c - frac) < 1e-9), None)
        if hedges is None:
            raise RuleSyntaxError(f"no hedge has the code {frac} in a FIS rule", pos)
        if k > len(v.terms) or (k == 0 and hedges != ("any",)):
            raise RuleSyntaxError(f"'{v.name}' has no term number {k}", pos)
        hedges = (("not",) if x < 0 else ()) + hedges
        term = None if k == 0 else v.terms[k - 1].name
        return m.Prop(v.name, hedges, term, pos, pos)


def _uncommented(line: str) -> str:
    """The line up to a `//` or `#` outside quotes (`Name='a#1'` keeps its #)."""
    quoted = False
    for i, c in enumerate(line):
        if c == "'":
            quoted = not quoted
        elif not quoted and (c == "#" or line.startswith("//", i)):
            return line[:i]
    return line


def _identifiers(r: m.Rule) -> m.Rule:
    """A verbose or symbolic rule's names as the variables' and terms' (identifiers)."""
    def walk(n):
        if isinstance(n, m.Prop):
            n.var = as_identifier(n.var)
            n.term = None if n.term is None else as_identifier(n.term)
        for k in ("inner", "left", "right", "operand"):
            if getattr(n, k, None) is not None:
                walk(getattr(n, k))
    walk(r.antecedent)
    for c in r.consequents:
        walk(c)
    return r


def read_fis(text: str, path: str = "<string>") -> m.Engine:
    """FIS text -> Engine (raises FzError at path:line:col)."""
    return _Reader(text, path).read(text)


# ---------------------------------------------------------------- writing

FL_TO_MF = {v: k for k, v in MF.items()}
FROM_FL = {k: tuple(order.index(i) for i in range(len(order))) for k, order in REORDER.items()}


def _n(x: float) -> str:
    return format_number(x)


def _flat(n: m.Node, ops: set, props: list) -> bool:
    if isinstance(n, m.Group):
        return _flat(n.inner, ops, props)
    if isinstance(n, m.Op):
        ops.add(n.op)
        return _flat(n.left, ops, props) and _flat(n.right, ops, props)
    if isinstance(n, m.Prop):
        props.append(n)
        return True
    return False


def _rule_codes(eng: m.Engine, r: m.Rule) -> Optional[str]:
    ops: set = set()
    props: list = []
    if not _flat(r.antecedent, ops, props) or len(ops) > 1:
        return None
    index = {v.name: i for i, v in enumerate(eng.inputs)}
    ins = ["0"] * len(eng.inputs)
    for p in props:
        i = index.get(p.var)
        if i is None or ins[i] != "0" or p.term is None:
            return None
        hedges = tuple(p.hedges)
        neg = hedges[:1] == ("not",)
        code = HEDGE_CODE.get(hedges[1:] if neg else hedges)
        if code is None:
            return None
        # `x is any T` is fuzzylite's `x is any`, code .99 with no term (as FLL's export
        # writes it: the same but for a NaN x); other hedges go with the term's number
        k = 0 if code == 0.99 else [t.name for t in eng.inputs[i].terms].index(p.term) + 1
        ins[i] = ("-" if neg else "") + _n(k + code)
    outs = ["0"] * len(eng.outputs)
    oindex = {v.name: i for i, v in enumerate(eng.outputs)}
    for c in r.consequents:
        i = oindex[c.var]
        hedges = tuple(c.hedges)
        neg = hedges[:1] == ("not",)
        code = HEDGE_CODE.get(hedges[1:] if neg else hedges)
        if outs[i] != "0" or code is None or code == 0.99:
            return None
        k = [t.name for t in eng.outputs[i].terms].index(c.term) + 1
        outs[i] = ("-" if neg else "") + _n(k + code)
    w = 1.0 if r.weight is None else r.weight
    return f"{' '.join(ins)}, {' '.join(outs)} ({_n(w)}) : {'2' if ops == {'or'} else '1'}"


def limits(eng: m.Engine) -> List[Dropped]:
    """What FIS cannot carry; each is removed from `eng` and returned."""
    out = variable_limits(eng, "a FIS file", "FIS", "lock") + unsupported_activation(eng, "FIS")
    span = origin_span
    for b in [b for b in eng.blocks if not b.enabled]:  # its rules never fire: the same
        out.append(Dropped(f"the disabled rule block '{b.name}' (FIS has one list of rules; "
                           f"its rules, which never fire, are left out)", span(b), False))
        eng.blocks.remove(b)
    first = eng.outputs[0] if eng.outputs else None
    for v in eng.outputs:
        if v.weighted_type == "Tsukamoto":
            out.append(Dropped(f"the Tsukamoto output '{v.name}' (FIS has Mamdani and "
                               f"Sugeno systems only)", span(v)))
        elif v.weighted_type == "TakagiSugeno" and any(
                t.kind not in ("Constant", "Linear", "Function") for t in v.terms):
            out.append(Dropped(f"the membership terms of the TSK output '{v.name}' and the "
                               f"rules' conclusions on them (a FIS sugeno output's terms are "
                               f"constant or linear)", span(v)))
            gone = {t.name for t in v.terms if t.kind not in ("Constant", "Linear", "Function")}
            v.terms = [t for t in v.terms if t.name not in gone]
            for b in eng.blocks:
                for r in b.rules:
                    r.consequents = [c for c in r.consequents
                                     if not (c.var == v.name and c.term in gone)]
        elif v.defuzzifier not in m.INTEGRAL and v.aggregation not in (None, "UnboundedSum"):
            out.append(Dropped(f"the aggregation {v.aggregation} of the TSK output "
                               f"'{v.name}' (a FIS sugeno system sums every rule's share)",
                               span(v)))
            v.aggregation = None
        elif (v.defuzzifier, v.aggregation) != (first.defuzzifier, first.aggregation):
            out.append(Dropped(f"the defuzzifier or aggregation of '{v.name}', other than "
                               f"'{first.name}''s (FIS has one of each per file)", span(v)))
    first_norm: dict = {}
    for b in eng.blocks:
        used: set = set()
        for r in b.rules:
            _ops(r.antecedent, used)
        for attr, op, key in (("conjunction", "and", "AndMethod"),
                              ("disjunction", "or", "OrMethod"),
                              ("implication", None, "ImpMethod")):
            v = getattr(b, attr)
            if v is None or (op is not None and op not in used) or not b.rules:
                continue
            first = first_norm.setdefault(attr, (v, b.name))
            if v != first[0]:
                out.append(Dropped(f"the {attr} {v} of rule block '{b.name}', other than "
                                   f"{first[0]} of rule block '{first[1]}' (FIS has one "
                                   f"{key} per file)", span(b)))
        if b.name:
            out.append(Dropped(f"the block name '{b.name}' (FIS has one list of rules; "
                               f"the rules are kept)", span(b), False))
        keep = []
        outs = {v.name for v in eng.outputs}
        for r in b.rules:
            read = next((p.var for p in _props(r.antecedent) if p.var in outs), None)
            if read is not None:  # fuzzylite's reading of a condition on an output
                out.append(Dropped(f"rule {r.label}: its condition reads the output "
                                   f"'{read}' (a FIS rule's conditions test inputs)", span(r)))
            elif not r.consequents:  # its only conclusions were on dropped terms
                out.append(Dropped(f"rule {r.label}: it concluded only on terms FIS cannot "
                                   f"carry", span(r)))
            elif _rule_codes(eng, r) is None:
                out.append(Dropped(f"rule {r.label}: a FIS rule joins at most one term per "
                                   f"input with one connector, and one term per output "
                                   f"(with not or one of fuzzylite's hedge codes)",
                                   span(r)))
            else:
                keep.append(r)
        b.rules = keep
    for b in eng.blocks:  # the file's one method each: the first block's that uses it
        for attr, (v, _) in first_norm.items():
            setattr(b, attr, v)
    return out


def _mf(t: m.Term) -> str:
    name = FL_TO_MF.get(t.kind, t.kind)
    if t.kind == "Function":
        return f"'{name}',[{t.formula}]"
    vals = list(t.params)
    if name in FROM_FL:
        vals = [vals[i] for i in FROM_FL[name]]
    if t.height != 1.0:
        vals.append(t.height)
    return f"'{name}',[{' '.join(_n(x) for x in vals)}]"


def write_fis(eng: m.Engine) -> str:
    """Engine -> FIS text (after `limits`)."""
    mamdani = any(o.defuzzifier in m.INTEGRAL for o in eng.outputs)
    block = eng.blocks[0] if eng.blocks else m.RuleBlock()
    rules = [r for b in eng.blocks for r in b.rules]
    inv_t = {v: k for k, v in TNORM.items()}
    inv_s = {v: k for k, v in SNORM.items()}
    defuzz = eng.outputs[0].defuzzifier if eng.outputs else "Centroid"
    agg = eng.outputs[0].aggregation if eng.outputs else None
    conj = next((b.conjunction for b in eng.blocks if b.conjunction), None)
    disj = next((b.disjunction for b in eng.blocks if b.disjunction), None)
    out = ["[System]", f"Name='{eng.name}'", f"Type='{'mamdani' if mamdani else 'sugeno'}'",
           "Version=2.0", f"NumInputs={len(eng.inputs)}", f"NumOutputs={len(eng.outputs)}",
           f"NumRules={len(rules)}", f"AndMethod='{inv_t.get(conj, 'min')}'",
           f"OrMethod='{inv_s.get(disj, 'max')}'",
           f"ImpMethod='{inv_t.get(block.implication, 'min') if mamdani else 'prod'}'",
           f"AggMethod='{inv_s.get(agg, 'max') if mamdani else 'sum'}'",
           f"DefuzzMethod='{ {v: k for k, v in DEFUZZ.items()}[defuzz] }'", ""]
    for head, vs in (("Input", eng.inputs), ("Output", eng.outputs)):
        for i, v in enumerate(vs, start=1):
            out += [f"[{head}{i}]", f"Name='{v.name}'", f"Range=[{_n(v.lo)} {_n(v.hi)}]",
                    f"NumMFs={len(v.terms)}"]
            out += [f"MF{k}='{t.name}':{_mf(t)}" for k, t in enumerate(v.terms, start=1)]
            if not v.enabled:  # fuzzylite's
                out.append("Enabled=0")
            if v.role == "output" and v.lock_range:
                out.append("LockRange=1")
            if v.role == "output" and v.lock_previous:
                out.append("LockPrevious=1")
            if v.role == "output" and not math.isnan(v.default):
                out.append(f"Default={_n(v.default)}")
            out.append("")
    out.append("[Rules]")
    out += [_rule_codes(eng, r) for r in rules]
    return "\n".join(out) + "\n"
