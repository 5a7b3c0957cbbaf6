"""An engine (model.py) as one `.fz` system: kind, settings, variables, terms.

`engine_to_system(engine, smap)` returns the `ir.System` and the comments
(descriptions that `.fz` has no field for) to print with it. Whatever the
engine says that `.fz` cannot say with the same meaning is an error at its
place in the foreign file (all of them at once, one diagnostic each), never a
silent approximation. The list of what is missing is `docs/interop.md`.

Decisions (each keeps fuzzylite's results):
- fuzzylite's settings live on rule blocks (conjunction, disjunction,
  implication, activation) and on outputs (aggregation, defuzzifier and its
  resolution). The block ones become system settings (the first block's that
  uses one); a block that uses another says its own (`and:` under `block`; a
  setting that no rule uses is irrelevant and is not written); the output ones are the first Mamdani output's, and an output
  that differs says its own (also its kind: a hybrid engine is a mamdani
  system whose TSK outputs say `defuzzify: weighted_average`).
- `lock-range` is `clip:` (inputs and outputs), always written: the defaults
  differ. A `default:` outside the range of an output with `lock-range: true`
  is written clipped, as fuzzylite clips it.
- `Binary`'s direction only says which side of `start` is 1, so an infinite
  direction is written `start + 1` (or `start - 1`): `.fz` terms take finite
  numbers.
- A TSK or Tsukamoto output's aggregation only groups repeated activations
  of one term (fuzzylite 8): the output's own `aggregation:` where a term is
  concluded twice; for a TSK output `none`/`UnboundedSum` is the per-rule sum
  `.fz` computes without one (a Tsukamoto point of the sum is not).
- Tsukamoto with WeightedSum is `defuzzify: tsukamoto_sum`.
- fuzzylite replaces a NaN value by the output's default: an output whose terms
  can make its value NaN for numbers (a Function; an infinite Constant or Linear
  value; on a Mamdani output a Constant outside [0, 1]) says `nan_default: yes`
  where its default is a number.
- An Automatic weighted defuzzifier has the type fuzzylite infers from the terms
  the rules conclude: membership functions not all monotonic ("inverse
  Tsukamoto") conclude z = T(w), `.fz`'s membership terms on a TSK output.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Dict, List, Optional, Tuple

from .. import ir
from .. import terms as terms_mod
from ..errors import Diagnostic, FzError, SourceMap
from ..format import format_name
from ..numbers import format_number
from . import model as m
from .model import Pos

MONOTONIC = {"Ramp", "Sigmoid", "SShape", "ZShape", "Concave", "Arc"}  # fuzzylite's


def num(x: float) -> ir.Num:
    return ir.Num(float(x))


class Problems:
    """Diagnostics at places in the foreign file; raised together."""

    def __init__(self, smap: SourceMap):
        self.smap = smap
        self.errors: List[Diagnostic] = []
        self.warnings: List[Diagnostic] = []

    def error(self, msg: str, pos: Pos, hint: Optional[str] = None) -> None:
        self.errors.append(self.smap.diag(msg, line=pos.line, col=pos.col, width=pos.width,
                                          hint=hint))

    def missing(self, what: str, pos: Pos) -> None:
        """A construct fuzzylite has and `.fz` lacks (see docs/interop.md)."""
        self.error(f"{what}: .fz cannot express this yet", pos,
                   hint="see docs/interop.md, 'What .fz cannot express yet'")

    def warn(self, msg: str, pos: Pos) -> None:
        self.warnings.append(self.smap.diag(msg, line=pos.line, col=pos.col, width=pos.width,
                                            severity="warning"))

    def raise_if_any(self) -> None:
        if self.errors:
            raise FzError(self.errors)


def check_name(p: Problems, name: str, pos: Pos, what: str) -> bool:
    try:
        format_name(name)
    except ValueError:
        p.error(f"the {what} name {name!r} cannot be written in a .fz file", pos)
        return False
    return True


# ---------------------------------------------------------------- kind


def _weighted_type(kind: str) -> str:
    """fuzzylite's WeightedDefuzzifier.infer_type of one term kind."""
    if kind in ("Constant", "Linear", "Function"):
        return "TakagiSugeno"
    return "Tsukamoto" if kind in MONOTONIC else "Automatic"  # Automatic: inverse Tsukamoto


def output_kind(p: Problems, o: m.Variable, concluded=None) -> Optional[str]:
    """"mamdani", "tsk" or "tsukamoto" for one output (None after an error).
    `concluded`: the names of its terms that rules of enabled blocks conclude."""
    d = o.defuzzifier
    if d is None:
        p.error(f"output '{o.name}' has no defuzzifier", o.at("defuzzifier"))
        return None
    if d in m.INTEGRAL:
        return "mamdani"
    if d not in m.WEIGHTED:
        p.error(f"unknown defuzzifier '{d}'", o.at("defuzzifier"))
        return None
    kinds = {t.kind for t in o.terms}
    wtype = o.weighted_type or "Automatic"
    if wtype == "Automatic":
        # fuzzylite infers the type from the terms the rules conclude (every rule
        # of an enabled block is triggered, whatever its degree): one type, or a
        # TypeError; membership functions that are not all monotonic are its
        # "inverse Tsukamoto", z = T(w), `.fz`'s membership terms on a TSK output
        last = {t.name: t.kind for t in o.terms}
        used = {last[n] for n in (concluded or ()) if n in last}
        types = {_weighted_type(k) for k in used or kinds}
        if not used and len(types) > 1:  # nothing concludes it: any type will do
            types = {"TakagiSugeno"}
        if len(types) > 1:
            p.error(f"output '{o.name}': its weighted defuzzifier's type is Automatic, and "
                    f"its rules conclude terms of several types ("
                    f"{', '.join(sorted(used))}): fuzzylite cannot infer one (a TypeError "
                    f"when it evaluates the engine)", o.at("defuzzifier"),
                    hint="say TakagiSugeno or Tsukamoto after the defuzzifier")
            return None
        wtype = types.pop() if types else "TakagiSugeno"
    if wtype == "Tsukamoto":
        bad = [t for t in o.terms if t.kind not in MONOTONIC]
        for t in bad:
            p.error(f"term '{t.name}': a {t.kind} term on a Tsukamoto output (its terms "
                    f"must be monotonic: {', '.join(sorted(MONOTONIC))})", t.pos)
        return None if bad else "tsukamoto"  # WeightedSum: `defuzzify: tsukamoto_sum`
    # other kinds on a TakagiSugeno output conclude their membership of the
    # activation degree (fuzzylite's z = T(w)): `.fz`'s too
    return "tsk"


def system_kind(p: Problems, eng: m.Engine) -> Tuple[str, Optional[int], Dict[str, str]]:
    concluded: Dict[str, set] = {}
    for b in eng.blocks:
        for r in (b.rules if b.enabled else ()):
            for c in r.consequents:
                concluded.setdefault(c.var, set()).add(c.term)
    kinds = {o.name: output_kind(p, o, concluded.get(o.name, ())) for o in eng.outputs}
    seen = {k for k in kinds.values() if k is not None}
    # a TSK engine is a tsk system; any Mamdani or Tsukamoto output makes it a
    # mamdani system, whose TSK outputs say `defuzzify: weighted_...` (hybrid)
    kind = "mamdani" if seen - {"tsk"} else "tsk"
    order = None
    if kind == "tsk":
        order = 1 if any(t.kind == "Linear" for o in eng.outputs for t in o.terms) else 0
    return kind, order, kinds


# ---------------------------------------------------------------- settings


FL_COMPARATORS = {"<": "lt", "<=": "le", "==": "eq", "!=": "ne", ">=": "ge", ">": "gt"}


def _activation(p: Problems, b: m.RuleBlock) -> Optional[ir.Setting]:
    """A rule block's activation as its `activation:` setting (None: General)."""
    if b.activation == "General":
        return None
    pos = b.at("activation")
    if b.activation is None:
        # fuzzylite (C++) activates such a block with General, as it does one that
        # says no activation; pyfuzzylite stops ("expected an activation method")
        p.warn("activation 'none' is read as General, as fuzzylite does (pyfuzzylite "
               "cannot process a rule block without an activation)", pos)
        return None
    name = b.activation.lower()
    parts = (b.activation_params or "").split()
    args: list = []
    try:
        if name == "threshold":
            if len(parts) != 2 or parts[0] not in FL_COMPARATORS:
                raise ValueError
            args = [FL_COMPARATORS[parts[0]], num(float(parts[1]))]
        elif name in ("first", "last", "highest", "lowest") and parts:
            if len(parts) != (2 if name in ("first", "last") else 1):
                raise ValueError
            n = float(parts[0])
            if not n.is_integer() or n < 1:
                raise ValueError
            args = [num(n)] + [num(float(x)) for x in parts[1:]]
        elif parts:
            raise ValueError
    except ValueError:
        p.error(f"activation {b.activation}: bad parameters '{b.activation_params}'", pos)
        return None
    if any(isinstance(a, ir.Num) and not math.isfinite(a.value) for a in args):
        p.error(f"activation {b.activation}: a parameter is not finite", pos)
        return None
    from ..check import MAX_ACTIVATION_RULES

    if name != "threshold" and args and args[0].value > MAX_ACTIVATION_RULES:
        p.error(f"activation {b.activation}: the number of rules is at most "
                f"{MAX_ACTIVATION_RULES} (fuzzylite's int), not {b.activation_params.split()[0]}",
                pos)
        return None
    return ir.Setting("activation", name, args=tuple(args))


def _block_norms(users, attr: str, key: str, table, value: Optional[str],
                 blocks: Dict[int, List[ir.Setting]]) -> None:
    """Blocks among `users` whose `attr` is not the system's `value` say their own."""
    for b in users:
        v = getattr(b, attr)
        if v is not None and v != value:
            blocks.setdefault(id(b), []).append(_setting(key, table[v]))


def _first(values) -> Optional[str]:
    """The first value that is set: where nothing uses a setting, any will do."""
    return next((v for v in values if v is not None), None)


def _setting(key: str, word: str) -> ir.Setting:
    return ir.Setting(key, word)


def system_settings(p: Problems, eng: m.Engine, kind: str, uses,
                    kinds: Dict[str, Optional[str]], own: Dict[str, List[ir.Setting]],
                    blocks: Optional[Dict[int, List[ir.Setting]]] = None
                    ) -> List[ir.Setting]:
    """System settings from blocks and outputs. `uses`: to_ir_rules.Uses (which
    blocks use and/or/implication, which outputs are concluded, repeated
    terms); `kinds`: each output's own kind ("mamdani", "tsk", "tsukamoto").
    Fills `own`: each output's settings of its own (a defuzzifier, aggregation
    or resolution other than the system's); and `blocks`: each rule block's own
    and/or/implication (id(block) -> settings) where it uses one other than the
    system's (the first block's that uses it)."""
    out: List[ir.Setting] = []
    blocks = {} if blocks is None else blocks
    for b in eng.blocks:
        act = _activation(p, b)
        if act is not None:
            blocks.setdefault(id(b), []).append(act)
    for key, attr, table, what in (("and", "conjunction", m.TNORMS, "conjunction"),
                                   ("or", "disjunction", m.SNORMS, "disjunction")):
        users = [b for b in eng.blocks if id(b) in uses.blocks_using[what]]
        for b in users:
            if getattr(b, attr) is None:
                p.error(f"a rule uses '{'and' if key == 'and' else 'or'}' but rule block "
                        f"{_block_name(b)} has {what}: none", uses.first_use[(id(b), what)])
        value = _first(getattr(b, attr) for b in (users or eng.blocks))
        _block_norms(users, attr, key, table, value, blocks)
        if value is not None:
            out.append(_setting(key, table[value]))
    if kind == "mamdani":
        users = [b for b in eng.blocks if id(b) in uses.blocks_using["implication"]]
        for b in users:
            if b.implication is None:
                p.error(f"rule block {_block_name(b)} concludes a Mamdani output but has "
                        f"implication: none", b.at("implication"))
        imp = _first(b.implication for b in (users or eng.blocks))
        _block_norms(users, "implication", "implication", m.TNORMS, imp, blocks)
        if imp is not None:
            out.append(_setting("implication", m.TNORMS[imp]))
    mam = [o for o in eng.outputs if kinds.get(o.name) == "mamdani"]
    for o in mam:
        if o.aggregation is None and o.name in uses.concluded:
            p.error(f"Mamdani output '{o.name}' has aggregation: none", o.at("aggregation"))
    # the system's aggregation, defuzzifier and resolution: the first Mamdani
    # output's (the first concluded one's aggregation); outputs that differ say their own
    concluded = [o for o in mam if o.name in uses.concluded and o.aggregation is not None]
    agg = _first(o.aggregation for o in concluded) or _first(o.aggregation for o in mam)
    tsuka = [o for o in eng.outputs if kinds.get(o.name) == "tsukamoto"]
    d = m.INTEGRAL.get(mam[0].defuzzifier) if mam else (_tsukamoto(tsuka[0]) if tsuka else None)
    res = (mam[0].resolution or m.DEFAULT_RESOLUTION) if mam else m.DEFAULT_RESOLUTION
    tsk = [o for o in eng.outputs if kinds.get(o.name) == "tsk"]
    if kind == "tsk":
        d = m.WEIGHTED.get(tsk[0].defuzzifier) if tsk else None
    if kind == "mamdani" and agg is not None:
        out.append(_setting("aggregation", m.SNORMS[agg]))
    if d is not None:
        out.append(_setting("defuzzify", d))
    if kind == "mamdani" and mam:
        out.append(ir.Setting("resolution", num(int(res))))
    for o in eng.outputs:
        k = kinds.get(o.name)
        mine: List[ir.Setting] = []
        if k == "mamdani":
            if m.INTEGRAL.get(o.defuzzifier) != d:
                mine.append(_setting("defuzzify", m.INTEGRAL[o.defuzzifier]))
            if o.aggregation is not None and o.aggregation != agg and o.name in uses.concluded:
                mine.append(_setting("aggregation", m.SNORMS[o.aggregation]))
            if (o.resolution or m.DEFAULT_RESOLUTION) != res:
                mine.append(ir.Setting("resolution", num(int(o.resolution))))
        elif k == "tsukamoto" and d != _tsukamoto(o):
            mine.append(_setting("defuzzify", _tsukamoto(o)))
        elif k == "tsk" and m.WEIGHTED.get(o.defuzzifier) != d:
            mine.append(_setting("defuzzify", m.WEIGHTED[o.defuzzifier]))
        # fuzzylite 8 joins the activations of one term with the aggregation (none:
        # their sum), `aggregation:` in .fz; for a TSK output the sum is each its share
        agg_o = o.aggregation or "UnboundedSum"
        weighs = any(t.kind not in ("Constant", "Linear", "Function") or _reads_x(t)
                     for t in o.terms)
        if k in ("tsk", "tsukamoto") and o.name in uses.repeated and \
                (agg_o != "UnboundedSum" or k == "tsukamoto" or weighs):  # z(w): one w
            mine.append(_setting("aggregation", m.SNORMS[agg_o]))
        own[o.name] = mine
    return out


def _reads_x(t: m.Term) -> bool:
    """A Function term that reads x (on a TSK output: the activation degree)."""
    from .formula import FormulaError, names_in, parse_formula
    try:
        return t.kind == "Function" and "x" in names_in(parse_formula(t.formula or ""))
    except FormulaError:
        return False


def _tsukamoto(o: m.Variable) -> str:
    """A Tsukamoto output's defuzzifier: the weighted average or sum of the points."""
    return "tsukamoto_sum" if o.defuzzifier == "WeightedSum" else "tsukamoto"


def _block_name(b: m.RuleBlock) -> str:
    return f"'{b.name}'" if b.name else "(unnamed)"


# ---------------------------------------------------------------- variables


def _range(p: Problems, v: m.Variable) -> Optional[ir.Range]:
    """The range as it is: infinite ends are `.fz`'s too (`[0, inf]`), and an output's
    may be one point (a Mamdani output's defuzzifier then gives NaN: its default)."""
    pos = v.at("range")
    point = v.role == "output" and v.lo == v.hi and math.isfinite(v.lo)
    if math.isnan(v.lo) or math.isnan(v.hi) or not (v.lo < v.hi or point):
        p.error(f"'{v.name}' has an empty or inverted range [{format_number(v.lo)}, "
                f"{format_number(v.hi)}]", pos)
        return None
    return ir.Range(num(v.lo), num(v.hi))


def _function_term(p: Problems, t: m.Term, where: str, names) -> Optional[ir.Term]:
    """A Function term as a formula term: of x (the variable's value) and the
    inputs on an input, of x (the point of the axis), the inputs and the outputs
    on a Mamdani output (evaluated per row), of the inputs and the outputs on a
    TSK output (x there is fuzzylite's activation degree)."""
    from .formula import FormulaError, names_in, parse_formula

    if t.height != 1.0:
        p.missing(f"term '{t.name}': a term height ({t.height}) other than 1", t.pos)
        return None
    try:
        e = parse_formula(t.formula or "")
    except FormulaError as err:
        if err.unsupported:
            p.missing(f"term '{t.name}': {err} in a Function formula", t.pos)
        else:
            p.error(f"term '{t.name}': {err} ({t.formula!r} is not a formula)", t.pos)
        return None
    inputs, earlier, owner = (tuple(names) + (None,))[:3]
    for n in names_in(e):
        if n == "x":  # the value of the term's variable; on a TSK output the degree
            if (where == "tsk" or owner != "x") and ("x" in inputs or "x" in earlier):
                what = "the activation degree" if where == "tsk" else f"the value of '{owner}'"
                p.missing(f"term '{t.name}': a Function formula whose 'x' ({what}) has the "
                          f"name of the variable 'x' too", t.pos)
                return None
            continue
        # outputs: their values of this evaluation where computed before, else of the
        # evaluation before (fuzzylite's); see imports.py for which (earlier)
        ok = (n in inputs or n in earlier) if where in ("input", "tsk", "mamdani") else False
        if ok and where == "input" and n not in inputs:
            p.warn(f"term '{t.name}' reads the output '{n}': its value of the evaluation "
                   f"before, NaN before the first (and wherever '{n}' is NaN): where "
                   f"that makes a rule's degree NaN, fuzzylite takes it as 0 and .fz "
                   f"propagates it (as for a NaN input)", t.pos)
        if not ok:
            what = {"input": "x, the inputs and the outputs", "tsk": "x, the inputs "
                    "and the outputs", "mamdani": "x, the inputs and the outputs"
                    }.get(where, "x")
            p.missing(f"term '{t.name}': a Function formula that reads '{n}' (on "
                      f"{'an input' if where == 'input' else 'this output'} a formula reads "
                      f"{what})", t.pos)
            return None
    read = names_in(e)
    if where == "mamdani" and "x" not in read:
        p.warn(_ONE_NUMBER.format(what=f"term '{t.name}': a Function formula of no x"), t.pos)
    return ir.Term(t.name, "formula", (), formula=e)


# fuzzylite's C++ evaluates a membership point by point, so a term that does not read
# x is its one value at every point of the axis, as in .fz; pyfuzzylite's Function and
# Linear return one number for the whole axis, which its defuzzifiers then integrate
# as if it were one point's (a Centroid of the sum of the grid's points)
_ONE_NUMBER = ("{what} on a Mamdani output: its membership is one number per row, taken "
               "at every point of the axis (fuzzylite's C++ reads it so; pyfuzzylite "
               "gives one number for the whole axis and defuzzifies it otherwise); export "
               "writes it with + 0 * x, which both read as .fz does")


def _constant_membership(p: Problems, t: m.Term, where: str, n_inputs: int,
                         names) -> Optional[ir.Term]:
    """A Constant or Linear term as a membership function: fuzzylite's value, which does
    not depend on x: `0.5*rectangle(-inf, inf)` (a negative value: `formula(-0.5)`), on
    an input `formula(c1*a + c2*b + k)` (fuzzylite's sum, in its order)."""
    whose = {"input": "an input", "tsk": "a TSK output"}.get(where, "a Mamdani output")
    params = list(t.params)
    if any(math.isnan(x) for x in params):
        p.error(f"term '{t.name}' has a nan parameter", t.pos)
        return None
    if where == "input" and not all(math.isfinite(x) for x in params):
        # fuzzylite's arithmetic (IEEE), as a formula's: inf, and inf * 0 = nan
        p.warn(f"term '{t.name}': an infinite parameter: " + (
            "where the membership is not a number or infinite, .fz's rules propagate it, "
            "fuzzylite's take the degree as 0 (an infinite one as 1)"), t.pos)
    if t.kind == "Constant":
        v = params[0]
        if 0 <= v < math.inf:  # v times 1 everywhere: a term fuzzylite reads back as it is
            one = ir.Term(t.name, "rectangle", (num(-math.inf), num(math.inf)))
            return one if v == 1 else replace(one, height=num(v))
        return ir.Term(t.name, "formula", (), formula=ir.Lit(num(v)))
    inputs, owner = tuple(names)[0], (tuple(names) + (None, None))[2]
    if where == "mamdani":
        p.warn(_ONE_NUMBER.format(what=f"term '{t.name}': a Linear term"), t.pos)
    if len(params) not in (n_inputs, n_inputs + 1):
        p.error(f"Linear term '{t.name}' has {len(params)} coefficients; the engine has "
                f"{n_inputs} inputs, so it takes {n_inputs} or {n_inputs + 1} "
                f"(the constant last)", t.pos)
        return None
    if "x" in inputs and (owner != "x" or where in ("tsk", "mamdani")):
        p.missing(f"term '{t.name}': a Linear term of {whose} '{owner}' reading the input "
                  f"'x' (a formula's x is the value of '{owner}')", t.pos)
        return None
    e: Optional[ir.Expr] = None
    for c, name in zip(params, inputs):
        part = ir.BinOp("*", ir.Lit(num(c)), ir.Var(name))
        e = part if e is None else ir.BinOp("+", e, part)
    if len(params) > n_inputs:
        k = ir.Lit(num(params[-1]))
        e = k if e is None else ir.BinOp("+", e, k)
    return ir.Term(t.name, "formula", (), formula=e if e is not None else ir.Lit(num(0.0)))


def convert_term(p: Problems, t: m.Term, where: str, n_inputs: int,
                 names=((), ())) -> Optional[ir.Term]:
    """One term; where: "input", "mamdani" or "tsk" (the owner's role); names:
    (the input names, the TSK outputs declared before) for Function formulas."""
    if not check_name(p, t.name, t.pos, "term"):
        return None
    fz, _ = m.TERM_KINDS.get(t.kind, (None, 0))
    if t.kind == "Function":
        return _function_term(p, t, where, names)
    if fz is None:
        p.missing(f"term '{t.name}': the {t.kind} term kind", t.pos)
        return None
    height = None
    if t.height != 1.0:
        if t.kind in ("Constant", "Linear"):
            p.missing(f"term '{t.name}': a height ({t.height}) on a {t.kind} term", t.pos)
            return None
        if not (math.isfinite(t.height) and t.height >= 0):
            p.error(f"term '{t.name}' has the height {t.height} (a number >= 0)", t.pos)
            return None
        height = num(t.height)
    output_only = t.kind in ("Constant", "Linear")
    if where == "tsukamoto" and t.kind not in MONOTONIC:
        return None  # reported by output_kind
    if where != "tsk" and output_only:
        return _constant_membership(p, t, where, n_inputs, names)
    if where == "tsk" and output_only and \
            not all(math.isfinite(x) for x in t.params):
        # fuzzylite's z, IEEE arithmetic: a formula's; where a rule of strength 0
        # gives 0 * inf (NaN), fuzzylite's output is its default: `nan_default: yes`
        return _constant_membership(p, t, where, n_inputs, names)
    params = list(t.params)
    if any(math.isnan(x) for x in params):
        p.error(f"term '{t.name}' has a nan parameter", t.pos)
        return None
    if t.kind == "Binary" and math.isfinite(params[0]) and math.isinf(params[1]):
        params[1] = params[0] + (1.0 if params[1] > 0 else -1.0)
    if t.kind == "Linear":
        if len(params) not in (n_inputs, n_inputs + 1):
            p.error(f"Linear term '{t.name}' has {len(params)} coefficients; the engine has "
                    f"{n_inputs} inputs, so it takes {n_inputs} or {n_inputs + 1} "
                    f"(the constant last)", t.pos)
            return None
        const = params[n_inputs] if len(params) > n_inputs else 0.0
        params = [const] + params[:n_inputs]
    if t.kind == "Discrete" and (len(params) < 2 or len(params) % 2):
        p.error(f"Discrete term '{t.name}' needs pairs of x y values", t.pos)
        return None
    if t.kind == "Discrete" and any(b < a for a, b in zip(params[0:-2:2], params[2::2])):
        p.warn(f"term '{t.name}': the Discrete points are not sorted by x: .fz reads them "
               f"sorted, fuzzylite (which expects them sorted) as they stand, so the "
               f"degrees differ", t.pos)
    if not all(math.isfinite(x) or terms_mod.infinite_ok(fz, i, x)
               for i, x in enumerate(params)):
        p.missing(f"term '{t.name}': an infinite parameter in a {t.kind} term (.fz's "
                  f"TSK output terms take finite numbers)", t.pos)
        return None
    if any(math.isinf(x) and not _shoulder(fz, i, x) for i, x in enumerate(params)):
        p.warn(f"term '{t.name}': an infinite parameter: where the membership is not a "
               f"number (inf - inf, 0*inf, inf/inf), .fz's rules propagate NaN, fuzzylite's "
               f"take the degree as 0 (an infinite one as 1)", t.pos)
    return ir.Term(t.name, fz, tuple(num(x) for x in params), height=height)


def _shoulder(kind: str, i: int, x: float) -> bool:
    """An open shoulder (trapezoid(-inf, -inf, 2, 4)): 1 on that side, never NaN."""
    sign = terms_mod.INFINITE.get(kind, {}).get(i)
    return sign is not None and (sign == 0 or (x > 0) == (sign > 0))


def _terms(p: Problems, v: m.Variable, where: str, n_inputs: int,
           names=((), ())) -> Tuple[ir.Term, ...]:
    """A variable's terms. A name given twice: fuzzylite's rules use the last
    definition, so the earlier ones can never be used and are left out."""
    last = {t.name: k for k, t in enumerate(v.terms)}
    out = []
    for k, t in enumerate(v.terms):
        if last[t.name] != k:
            p.warn(f"'{v.name}' defines the term '{t.name}' again on line "
                   f"{v.terms[last[t.name]].pos.line}; fuzzylite uses the last definition, so "
                   f"this one is left out", t.pos)
            continue
        c = convert_term(p, t, where, n_inputs, tuple(names)[:2] + (v.name,))
        if c is not None:
            out.append(c)
    return tuple(out)


# fuzzylite's norms whose formulas are not .fz's outside [0, 1] or on NaN:
# np.where(max(a, b) == 1, min(a, b), 0) is .fz's `b if a == 1, a if b == 1` on
# [0, 1] only; DrasticSum and NilpotentMaximum compare a NaN, which .fz's propagate
_OUTSIDE_01 = ("DrasticProduct", "DrasticSum", "NilpotentMaximum")


def check_outside_norms(p: Problems, eng: m.Engine, kinds: Dict[str, Optional[str]]) -> None:
    """A Constant outside [0, 1] (infinite too) on a Mamdani output whose aggregation,
    or the implication of an enabled block that concludes it, is one of _OUTSIDE_01:
    refused (fuzzylite's values differ from .fz's there)."""
    for v in eng.outputs:
        if kinds.get(v.name) != "mamdani":
            continue
        odd = [t for t in v.terms if t.kind == "Constant" and t.params and
               not 0 <= t.params[0] <= 1 and not math.isnan(t.params[0])]
        if not odd:
            continue
        bad = [f"aggregation is {v.aggregation}"] if v.aggregation in _OUTSIDE_01 else []
        bad += [f"implication is {i}" for i in sorted(
            {b.implication for b in eng.blocks if b.enabled and b.implication in _OUTSIDE_01
             and any(c.var == v.name for r in b.rules for c in r.consequents)})]
        for t in odd if bad else ():
            p.missing(f"term '{t.name}': a Constant outside [0, 1] ({t.params[0]:g}) on a "
                      f"Mamdani output whose {' and '.join(bad)} (fuzzylite's DrasticProduct, "
                      f"DrasticSum and NilpotentMaximum are not .fz's outside [0, 1] or on "
                      f"NaN: DrasticProduct(1, inf) is 0, DrasticSum(0, -0.5) and "
                      f"NilpotentMaximum(0, nan) are 1, where .fz's give inf, -0.5 and nan)",
                      t.pos)


def _may_be_nan(v: m.Variable, kind: str) -> bool:
    """Whether output v's value may be NaN for numeric inputs, which fuzzylite then
    replaces by its default (`nan_default: yes`): a Function term; a Constant or Linear
    term with an infinite value (a rule of strength 0 gives 0 * inf); on a Mamdani
    output a Constant outside [0, 1] (an aggregate with no positive maximum, or 0/0)."""
    for t in v.terms:
        if t.kind == "Function":
            return True
        if t.kind in ("Constant", "Linear") and not all(math.isfinite(x) for x in t.params):
            return True
        if kind == "mamdani" and t.kind == "Constant" and t.params and \
                not 0 <= t.params[0] <= 1:
            return True
    return False


def _yes(b: bool) -> str:
    return "yes" if b else "no"


def convert_input(p: Problems, v: m.Variable, n_inputs: int,
                  names=((), ())) -> Optional[ir.Input]:
    rng = _range(p, v)
    terms = _terms(p, v, "input", n_inputs, names)
    if rng is None:
        return None
    off = () if v.enabled else (_setting("enabled", "no"),)  # its conditions are 0
    return ir.Input((v.name,), range=rng, doc=v.description,
                    settings=(_setting("clip", _yes(v.lock_range)),) + off, terms=terms)


def convert_output(p: Problems, v: m.Variable, kind: str, n_inputs: int,
                   own: Tuple[ir.Setting, ...] = (), names=((), ())) -> Optional[ir.Output]:
    # fuzzylite ignores the range of an output that does not lock it; a TSK
    # output's range matters for nothing else, so an empty or infinite one is left out
    free = kind == "tsk" and not v.lock_range and (
        v.lo == v.hi or not (math.isfinite(v.lo) and math.isfinite(v.hi)))
    rng = None if free else _range(p, v)
    terms = _terms(p, v, kind, n_inputs, names)
    if rng is None and not free:
        return None
    default = v.default
    if v.lock_range and not math.isnan(default):
        default = min(max(default, v.lo), v.hi)
    settings = tuple(own) + (ir.Setting("default", num(default)),) + (
        () if free else (_setting("clip", _yes(v.lock_range)),)) + (
        (_setting("hold", "yes"),) if v.lock_previous else ()) + (
        (_setting("nan_default", "yes"),) if not math.isnan(default) and
        not v.lock_previous and _may_be_nan(v, kind) else ()) + (
        () if v.enabled else (_setting("enabled", "no"),))  # never computed: NaN
    return ir.Output(v.name, range=rng, doc=v.description, settings=settings, terms=terms)
