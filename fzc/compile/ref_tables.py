"""What the reference evaluator needs to know about a system, read off the IR.

`Tables(system)` resolves settings (with the defaults of docs/semantics.md),
variables (inputs, derived inputs; their ranges, terms and clipping), named
conditions and outputs (kind, range, terms, classes, default, clipping).
Everything unresolvable raises FzError here, before any evaluation.

Decisions the spec leaves open (reported to the lead):
- an input or derived input declared `: DOMAIN` with terms of its own has both
  sets of terms (a name in both is an error); its range is its own if it
  gives one, else the domain's; `clip:` is read from the variable, then from
  the domain.
- a derived input may say `clip: yes` when it has a range.
- an output's kind comes from the output: a class output (`: a | b`) uses the
  classify rules in any system; a numeric output's kind is its defuzzifier's
  (its own `defuzzify:`, else the system's): weighted_average/weighted_sum
  "tsk", tsukamoto "tsukamoto", the others "mamdani" (a numeric output in a
  classify system is an error).
- `default:` is not clipped (it is not a defuzzified value).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Dict, Optional, Tuple

from .. import ir, terms
from ..errors import Diagnostic, FzError
from .ref_ops import AND_NORMS, DEFUZZIFIERS, OR_NORMS, TSK_DEFUZZIFIERS

# a mamdani system's defuzzifiers: the integral ones, and Tsukamoto's
MAMDANI_SYSTEM_DEFUZZIFIERS = tuple(DEFUZZIFIERS) + ("tsukamoto", "tsukamoto_sum")

DEFAULTS = {
    "and": "product",
    "or": "max",
    "implication": "min",
    "aggregation": "max",
    "classify": "winner",
    "hedges": "membership",
}


def err(msg, span=None) -> FzError:
    """An FzError at span (line and column; the IR keeps no file name)."""
    if span is None:
        return FzError(msg)
    return FzError(Diagnostic(msg, line=span.line, col=span.col))


@dataclass
class Variable:
    """An input or a derived input, as conditions see it."""

    name: str
    owner: str                      # the declaration that owns its terms
    range: Optional[Tuple[float, float]]
    terms: Dict[str, ir.Term]
    clip: bool
    derived: Optional[ir.Let] = None
    enabled: bool = True  # `enabled: no`: every `x is ...` on it is 0 (its value is read still)


@dataclass
class Output:
    name: str
    kind: str                       # "tsk" | "mamdani" | "class"
    range: Optional[Tuple[float, float]]
    terms: Dict[str, ir.Term] = field(default_factory=dict)
    classes: Tuple[str, ...] = ()
    default: float = math.nan
    clip: bool = True
    decl: Optional[ir.Output] = None
    # its own defuzzifier, aggregation and resolution (the system's unless it says)
    defuzzify: Optional[str] = None
    aggregation: Optional[str] = None
    resolution: int = 200
    hold: bool = False  # `hold: yes`: where no rule fires (or NaN), the previous value
    enabled: bool = True  # `enabled: no`: never computed, NaN (no default, no hold)
    nan_default: bool = False  # `nan_default: yes`: a NaN value is the default too


def _setting(settings, key):
    for s in settings:
        if s.key == key:
            return s
    return None


def _yes_no(s: Optional[ir.Setting], default: bool) -> bool:
    if s is None:
        return default
    if isinstance(s.value, str) and not s.quoted and s.value in ("yes", "no"):
        return s.value == "yes"
    raise err(f"'{s.key}' is yes or no", s.span)


def _range(r: Optional[ir.Range]):
    return None if r is None else (float(r.lo.value), float(r.hi.value))


def _term_table(owner: str, *groups) -> Dict[str, ir.Term]:
    table: Dict[str, ir.Term] = {}
    for group in groups:
        for t in group:
            if t.name in table:
                raise err(f"'{owner}' has two terms named '{t.name}'", t.span)
            if t.kind == terms.FORMULA and t.formula is not None:
                table[t.name] = t
                continue
            k = terms.get(t.kind)
            if k is None:
                raise err(f"unknown term kind '{t.kind}'", t.kind_span or t.span)
            if not k.arity_ok(len(t.args)):
                raise err(f"{t.kind} takes {k.arity_text()}, not {len(t.args)}", t.span)
            table[t.name] = t
    return table


class Tables:
    def __init__(self, system: ir.System):
        self.system = system
        if system.kind not in ("tsk", "mamdani", "classify"):
            raise err(f"unknown system kind '{system.kind}'", system.kind_span)
        self._read_settings()
        self._read_variables()
        self._read_outputs()

    # ------------------------------------------------------------ settings
    def _word(self, key, allowed):
        s = _setting(self.system.settings, key)
        if s is None:
            return DEFAULTS.get(key)
        if not isinstance(s.value, str) or s.value not in allowed:
            raise err(f"'{key}' is one of {', '.join(sorted(allowed))}", s.span)
        return s.value

    def _read_settings(self):
        kind = self.system.kind
        self.and_ = self._word("and", AND_NORMS)
        self.or_ = self._word("or", OR_NORMS)
        self.implication = self._word("implication", AND_NORMS)
        self.aggregation = self._word("aggregation", OR_NORMS)
        self.classify = self._word("classify", ("winner", "weighted"))
        # where a Mamdani conclusion's hedges apply: "membership" or "strength"
        self.hedges = self._word("hedges", ("membership", "strength"))
        if kind == "tsk":
            self.defuzzify = self._word("defuzzify", TSK_DEFUZZIFIERS) or "weighted_average"
        elif kind == "mamdani":
            self.defuzzify = self._word("defuzzify", MAMDANI_SYSTEM_DEFUZZIFIERS) or "centroid"
        else:
            self.defuzzify = None
        self.resolution = _resolution(_setting(self.system.settings, "resolution"), 200)

    # ------------------------------------------------------------ variables
    def _read_variables(self):
        sys_ = self.system
        self.domains: Dict[str, ir.Domain] = {}
        for d in sys_.domains:
            if d.name in self.domains:
                raise err(f"two domains are named '{d.name}'", d.span)
            self.domains[d.name] = d
        self.vars: Dict[str, Variable] = {}
        for decl in sys_.input_decls:
            for name in decl.names:
                self._add_var(name, decl.names[0], decl, None)
        cond_names = sys_.condition_names()
        self.conditions: Dict[str, ir.Let] = {}
        self.derived: Tuple[ir.Let, ...] = ()
        for let in sys_.lets:
            if let.name in self.vars or let.name in self.conditions:
                raise err(f"'{let.name}' is declared twice", let.span)
            if let.name in cond_names:
                self.conditions[let.name] = let
            else:
                self._add_var(let.name, let.name, let, let)
                self.derived += (let,)

    def _add_var(self, name, owner, decl, let):
        if name in self.vars:
            raise err(f"'{name}' is declared twice", decl.span)
        dom = None
        if decl.domain is not None:
            dom = self.domains.get(decl.domain)
            if dom is None:
                raise err(f"no domain named '{decl.domain}'", decl.domain_span or decl.span)
        rng = _range(decl.range) or (_range(dom.range) if dom else None)
        table = _term_table(owner, dom.terms if dom else (), decl.terms)
        clip_s = _setting(decl.settings, "clip") or (_setting(dom.settings, "clip") if dom else None)
        clip = _yes_no(clip_s, False)
        if clip and rng is None:
            raise err(f"'{name}' has no range to clip to", clip_s.span)
        on = _yes_no(_setting(decl.settings, "enabled"), True)
        self.vars[name] = Variable(name, owner, rng, table, clip, let, on)

    # ------------------------------------------------------------ outputs
    def _read_outputs(self):
        kind = self.system.kind
        self.outputs: Dict[str, Output] = {}
        for o in self.system.outputs:
            if o.name in self.outputs or o.name in self.vars or o.name in self.conditions:
                raise err(f"'{o.name}' is declared twice", o.span)
            if o.classes:
                okind = "class"
                if len(set(o.classes)) != len(o.classes):
                    raise err(f"output '{o.name}' repeats a class label", o.span)
            elif kind == "classify":
                raise err(f"a classify system's outputs are class labels "
                          f"(`output {o.name}: a | b`)", o.span)
            else:
                okind = kind
            defuzzify = aggregation = None
            resolution = self.resolution
            if okind in ("tsk", "mamdani"):
                allowed = TSK_DEFUZZIFIERS if kind == "tsk" else MAMDANI_SYSTEM_DEFUZZIFIERS \
                    + TSK_DEFUZZIFIERS
                s = _setting(o.settings, "defuzzify")
                defuzzify = self.defuzzify
                if s is not None:
                    if not isinstance(s.value, str) or s.value not in allowed:
                        raise err(f"'defuzzify' is one of {', '.join(sorted(allowed))}", s.span)
                    defuzzify = s.value
                okind = output_kind(defuzzify)
                # a Mamdani output's aggregation is the system's unless it says; a TSK
                # or Tsukamoto output's only its own (None: each conclusion its share)
                aggregation = self.aggregation if okind == "mamdani" else None
                s = _setting(o.settings, "aggregation")
                if s is not None:
                    if not isinstance(s.value, str) or s.value not in OR_NORMS:
                        raise err(f"'aggregation' is one of {', '.join(sorted(OR_NORMS))}",
                                  s.span)
                    aggregation = s.value
                if okind == "mamdani":
                    resolution = _resolution(_setting(o.settings, "resolution"), self.resolution)
            table = _term_table(o.name, o.terms)
            for t in table.values():
                is_out = t.kind in terms.OUTPUT_ONLY
                # a TSK output's membership term concludes its membership of the strength
                if okind != "tsk" and is_out:
                    raise err(f"{t.kind}(...) is a TSK output term", t.span)
                if okind == "tsukamoto" and t.kind not in terms.MONOTONIC:
                    raise err(f"a Tsukamoto output's terms are monotonic "
                              f"({', '.join(sorted(terms.MONOTONIC))}), not {t.kind}", t.span)
            rng = _range(o.range)
            if okind == "mamdani" and rng is None:
                raise err(f"Mamdani output '{o.name}' needs a range", o.span)
            default = math.nan
            s = _setting(o.settings, "default")
            if s is not None:
                if isinstance(s.value, ir.Num):
                    default = float(s.value.value)
                elif s.value == "nan" and not s.quoted:
                    default = math.nan
                else:
                    raise err("'default' is a number or nan", s.span)
            clip = _yes_no(_setting(o.settings, "clip"), True)
            hold_s = _setting(o.settings, "hold")
            hold = _yes_no(hold_s, False)
            if hold and okind == "class":
                raise err("'hold' is for numeric outputs", hold_s.span)
            on = _yes_no(_setting(o.settings, "enabled"), True)
            nan_s = _setting(o.settings, "nan_default")
            nan_default = _yes_no(nan_s, False)
            if nan_default and okind == "class":
                raise err("'nan_default' is for numeric outputs", nan_s.span)
            if not on:  # fuzzylite leaves a disabled output's value as it is: NaN
                default, hold = math.nan, False
            self.outputs[o.name] = Output(o.name, okind, rng, table, tuple(o.classes), default,
                                          clip and rng is not None, o, defuzzify, aggregation,
                                          resolution, hold, on, nan_default)


def output_kind(defuzzify: str) -> str:
    """A numeric output's kind from its defuzzifier: "tsk", "tsukamoto" or "mamdani"."""
    if defuzzify in TSK_DEFUZZIFIERS:
        return "tsk"
    return "tsukamoto" if defuzzify in ("tsukamoto", "tsukamoto_sum") else "mamdani"


def _resolution(s: Optional[ir.Setting], default: int) -> int:
    if s is None:
        return default
    v = s.value.value if isinstance(s.value, ir.Num) else None
    if v is None or v != int(v) or v < 2:
        raise err("'resolution' is an integer >= 2", s.span)
    return int(v)
