"""`fzc lint`: the interpretability of a rule file's fuzzy sets, at their source positions.

Four kinds of finding, each a warning at a place in the file:

  similar      two sets of one owner (an input's own terms, a domain's terms, a
               derived input's terms) whose overlap (eq 18) exceeds delta_th or
               whose distance (eq 16, normalised by the owner's range) is under
               rho_cutoff: the measures of the tuner's merging step
               (fzc/tune/interpret.py). Reported at the later set.
  gap          a stretch of a variable's range where no set reaches the coverage
               level (0.5). Reported at the variable (or domain).
  never_fires  a rule whose strength stays below epsilon over the inputs' ranges.
               Reported at the rule (a mirror's rules at the mirror).
  unused       a set that no rule or named condition tests (input side), or a
               Mamdani output term that no rule concludes.

Measures for sets that are not Gaussians: a set's *peak* is the middle of the
highest stretch of its membership on a grid over the range, its *sigma* the
half-width of the cut at half its height divided by sqrt(ln 2) (exactly the
paper's sigma for a Gaussian); overlap is max(mu_p(peak_q), mu_q(peak_p)),
evaluated with fzc.terms. For `gauss` (and `gaussian`, sigma = sqrt(2) sd) the
closed forms of eqs 16 and 18 are used.

Heights and formulas: a set's membership is its height times its kind's
(`0.8*triangle(...)` never reaches 1), in every measure: coverage, overlap
(eq 18 for Gaussians: each membership times its height), peak and half-height
width, rule strengths. A `formula(EXPR)` term that reads only `x` is
evaluated with the reference evaluator (fzc/compile/reference.py) and measured
like any set. One that reads other inputs is not a function of x alone: it is
compared with no set, the owner holding it is not checked for gaps, and a rule
that tests it is evaluated on a grid over its inputs and the formula's.

Rules that never fire: when a rule's condition reads each input at most once
(through one `x is T` each, no derived inputs: every rule of the paper's
files), the highest strength over the grid of every input is exact by interval
evaluation (norms and hedges are monotone, `not` reverses): cheap for any
number of inputs. Otherwise the rule is evaluated (fzc.compile.reference) on a
product grid over the inputs it reads (at most ~50,000 points, so coarser for
more inputs), each axis holding the peaks of the sets tested on it; the
message then says "on a grid".
"""

from __future__ import annotations

import math
import sys
import warnings
from dataclasses import dataclass
from typing import Dict, Iterable, List, Optional, Tuple

import click
import numpy as np

from .. import ir
from .. import terms as term_kinds
from ..cliutil import FiniteFloatRange
from ..errors import Diagnostic, FzError, SourceMap
from .interpret import DELTA_TH, GAUSS_SCALE, RHO_CUTOFF, distance, gauss_membership

KINDS = ("similar", "gap", "never_fires", "unused")
COVERAGE = 0.5
GRID = 201
MAX_GRID = 100_000  # points per range: more only costs time and memory
EPSILON = 1e-6
_SAMPLE_BUDGET = 50_000
_LN2 = math.sqrt(math.log(2.0))


@dataclass(frozen=True)
class Finding:
    kind: str  # one of KINDS
    diagnostic: Diagnostic


# ---------------------------------------------------------------- set measures


_HEIGHT = 0.01  # sets lower than this over the whole range are not compared


def _scale(term: ir.Term) -> float:
    """A term's height (`0.8*triangle(...)`), 1 when it has none."""
    return 1.0 if term.height is None else float(term.height.value)


def membership_of_x(term: ir.Term, reference=None):
    """The membership function x -> degrees (arrays) of an input side term, its
    height included, or None where it is not a function of x alone: a
    `formula(...)` term that reads other inputs, a TSK output term, an unknown
    kind. A formula of x alone is evaluated with the reference evaluator
    (fzc/compile/reference.py; `reference`: a function returning the system's
    Reference, called on first use; None: one of an empty system).
    """
    if term.kind == term_kinds.FORMULA:
        if term.formula is None or set(ir.names_in(term.formula)) - {"x"}:
            return None
        box = []

        def formula(x):
            x = np.atleast_1d(np.asarray(x, dtype=float))
            if not box:
                box.append((reference or _bare_reference)())
            with np.errstate(all="ignore"):
                return np.asarray(box[0]._formula(term, {"x": x}, x), dtype=float)
        return formula
    kind = term_kinds.KINDS.get(term.kind)
    if kind is None or term.kind in term_kinds.OUTPUT_ONLY or not kind.arity_ok(len(term.args)):
        return None
    h = _scale(term)

    def mu(x):
        m = term_kinds.membership(term.kind, x, term.args)
        return m if term.height is None else h * m
    return mu


def _bare_reference():
    """A reference evaluator of an empty system: enough to evaluate a formula of x."""
    from ..compile.reference import Reference
    return Reference(ir.System("_", "tsk", 0, ()))


@dataclass(frozen=True)
class _Set:
    term: ir.Term
    owner: str
    lo: float
    hi: float
    peak: float    # the middle of its highest stretch on the range
    sigma: float   # the paper's sigma, or its equivalent (see the module doc)
    height: float  # its highest membership on the range (its term's height at most)
    fn: object = None  # its membership function of x (membership_of_x)

    def mu(self, x):
        return self.fn(x)

    @property
    def gaussian(self) -> bool:
        return self.term.kind in GAUSS_SCALE


def _term_knots(term: ir.Term) -> List[float]:
    """A term's finite numbers, sorted, and the midpoints between neighbours."""
    v = sorted({float(a.value) for a in term.args
                if isinstance(a, ir.Num) and math.isfinite(a.value)})
    return v + [0.5 * (a + b) for a, b in zip(v, v[1:])]


def _shape(term: ir.Term, lo: float, hi: float, grid: int,
           fn=None) -> Tuple[float, float, float]:
    """(peak, sigma, height) of a set over [lo, hi] (see the module doc); fn: its
    membership function (membership_of_x), a term of a registered kind if None."""
    x = np.linspace(lo, hi, grid)
    fn = fn or membership_of_x(term)
    y = np.nan_to_num(fn(x), nan=0.0)
    top = float(y.max())
    if term.kind in GAUSS_SCALE:
        c, w = (float(a.value) for a in term.args)
        if lo <= c <= hi:
            top = _scale(term)
        return c, abs(w) * GAUSS_SCALE[term.kind], top
    if top <= 0.0:
        return 0.5 * (lo + hi), 0.0, 0.0
    i = int(np.argmax(y))
    j = i
    while j + 1 < len(x) and y[j + 1] >= top - 1e-12:
        j += 1
    # the stretch of the half-height cut that holds the peak
    a, b = i, j
    while a - 1 >= 0 and y[a - 1] >= 0.5 * top:
        a -= 1
    while b + 1 < len(x) and y[b + 1] >= 0.5 * top:
        b += 1
    return 0.5 * (x[i] + x[j]), 0.5 * (x[b] - x[a]) / _LN2, top


def _pair(p: _Set, q: _Set) -> Tuple[float, float]:
    """(overlap, distance) of two sets of one owner (eq 18, eq 16 normalised)."""
    span = p.hi - p.lo
    d = float(distance(p.peak / span, p.sigma / span, q.peak / span, q.sigma / span))
    if p.gaussian and q.gaussian:  # eq 18, each membership times its height
        ov = float(max(_scale(p.term) * gauss_membership(q.peak, p.peak, p.sigma),
                       _scale(q.term) * gauss_membership(p.peak, q.peak, q.sigma)))
    else:
        pp, qp = (np.array([min(max(s.peak, s.lo), s.hi)]) for s in (p, q))
        ov = float(max(np.nan_to_num(p.mu(qp))[0], np.nan_to_num(q.mu(pp))[0]))
    return ov, d


# ---------------------------------------------------------------- the system's sets


@dataclass
class _Owner:
    """A declaration that owns terms: a domain, an input declaration, a derived input."""

    name: str
    decl: object
    span: Optional[ir.Span]
    range: Optional[Tuple[float, float]]
    terms: Tuple[ir.Term, ...]
    domain: Optional[str] = None  # for inputs and lets: the domain they read


def _owners(system: ir.System) -> List[_Owner]:
    domains = {d.name: d for d in system.domains}
    conditions = system.condition_names()
    out = []

    def rng(decl):  # a finite window where a range has an infinite end
        if decl.range is not None:
            return term_kinds.view_range(decl.range.lo.value, decl.range.hi.value, decl.terms)
        d = domains.get(getattr(decl, "domain", None) or "")
        return (term_kinds.view_range(d.range.lo.value, d.range.hi.value, d.terms)
                if d is not None else None)

    for item in system.body:
        if isinstance(item, ir.Domain):
            out.append(_Owner(item.name, item, item.name_span or item.span, rng(item),
                              item.terms))
        elif isinstance(item, ir.Input):
            span = item.name_spans[0] if item.name_spans else item.span
            out.append(_Owner(item.names[0], item, span, rng(item), item.terms, item.domain))
        elif isinstance(item, ir.Let) and item.name not in conditions:
            out.append(_Owner(item.name, item, item.name_span or item.span, rng(item),
                              item.terms, item.domain))
    return out


def _fmt(v: float) -> str:
    return f"{v:.3g}"


class _Linter:
    def __init__(self, module, system: ir.System, delta_th, rho_cutoff, coverage, grid,
                 epsilon):
        self.m = module
        self.system = system
        self.smap = SourceMap(module.text, module.path)
        self.delta_th, self.rho_cutoff = float(delta_th), float(rho_cutoff)
        self.coverage, self.grid, self.eps = float(coverage), int(grid), float(epsilon)
        if self.grid < 2:
            raise FzError("--grid needs at least 2 points")
        self.owners = _owners(system)
        self.found: List[Finding] = []
        self._fns: Dict[int, object] = {}
        self._ref = None

    def reference(self):
        """The system's reference evaluator (fzc/compile/reference.py), made once."""
        if self._ref is None:
            from ..compile.reference import Reference
            self._ref = Reference(self.system)
        return self._ref

    def fn(self, term: ir.Term):
        """membership_of_x of a term (None: not a function of x alone), cached."""
        if id(term) not in self._fns:
            self._fns[id(term)] = membership_of_x(term, self.reference)
        return self._fns[id(term)]

    def warn(self, kind, message, span, hint=None):
        self.found.append(Finding(kind, self.smap.diag(message, span, severity="warning",
                                                       hint=hint)))

    # ------------------------------------------------------------ similar pairs
    def similar(self):
        for o in self.owners:
            if o.range is None or not o.range[0] < o.range[1]:
                continue
            sets = [_Set(t, o.name, *o.range, *_shape(t, *o.range, self.grid, self.fn(t)),
                         self.fn(t))
                    for t in o.terms if self.fn(t) is not None]
            sets = [x for x in sets if x.height >= _HEIGHT]
            for j in range(len(sets)):
                for i in range(j):
                    p, q = sets[i], sets[j]
                    ov, d = _pair(p, q)
                    if ov > self.delta_th or d < self.rho_cutoff:
                        self.warn("similar",
                                  f"sets '{p.term.name}' and '{q.term.name}' of '{o.name}' are "
                                  f"hard to tell apart: overlap {_beside(ov, self.delta_th)} "
                                  f"(eq 18, limit {self.delta_th:g}), distance "
                                  f"{_beside(d, self.rho_cutoff)} (eq 16, cutoff "
                                  f"{self.rho_cutoff:g})",
                                  q.term.name_span or q.term.span,
                                  hint="merge them, or move them apart")

    # ------------------------------------------------------------ coverage gaps
    def gaps(self):
        domains = {d.name: d for d in self.system.domains}
        for o in self.owners:
            seen = tuple(o.terms)
            if o.domain is not None and o.domain in domains:
                if not o.terms:
                    continue  # reported once, at the domain
                seen = tuple(domains[o.domain].terms) + seen
            seen = tuple(t for t in seen if t.kind not in term_kinds.OUTPUT_ONLY)
            if not seen or o.range is None or not o.range[0] < o.range[1]:
                continue
            fns = [self.fn(t) for t in seen]
            if any(f is None for f in fns):
                continue  # a formula that reads other inputs: its coverage is not of x alone
            lo, hi = o.range

            def top(x, fns=fns):
                return np.max([np.nan_to_num(f(x)) for f in fns], axis=0)

            # the sets' own numbers, and halfway between any two: a gap narrower than
            # the grid's step, between two sets' edges, is seen
            k = sorted({p for t in seen for p in _term_knots(t) if lo <= p <= hi})
            k += [0.5 * (a + b) for a, b in zip(k, k[1:])]
            x = np.unique(np.concatenate([np.linspace(lo, hi, self.grid), k]))
            below = top(x) < self.coverage
            if not below.any():
                continue
            edges = np.flatnonzero(np.diff(below.astype(np.int8)))
            starts = [0] if below[0] else []
            starts += [e + 1 for e in edges if below[e + 1]]
            for s in starts:
                e = s
                while e + 1 < len(x) and below[e + 1]:
                    e += 1
                a = lo if s == 0 else _crossing(top, x[s - 1], x[s], self.coverage)
                b = hi if e == len(x) - 1 else _crossing(top, x[e + 1], x[e], self.coverage)
                inner = np.concatenate([np.linspace(a, b, 65), x[s:e + 1]])
                worst = float(top(inner).min())
                sa, sb = _interval(a, b, hi - lo)
                self.warn("gap",
                          f"no set of '{o.name}' reaches {self.coverage:g} on [{sa}, {sb}] "
                          f"(the best membership falls to {_below(worst, self.coverage)})",
                          o.span, hint="widen or move a set, or add one")

    # ------------------------------------------------------------ rules
    def rules(self):
        from ..compile.ref_ops import AND_NORMS, OR_NORMS, apply_hedges
        from ..compile.ref_rules import expand_rules
        from ..compile.ref_tables import Tables

        t = Tables(self.system)
        self.tables = t
        self._hedge = apply_hedges
        mirrors = {b.name: b for b in self.system.blocks if isinstance(b, ir.Mirror)}
        self.used: set = set()
        expanded = expand_rules(self.system)
        sampled = []
        for k, r in enumerate(expanded):
            atoms = list(self._atoms(r.rule.condition, r, ()))
            for var, term, _ in atoms:
                self.used.add(self._term_owner(var, term))
            for c in r.rule.consequents:
                if isinstance(c, ir.IsTerm):
                    self.used.add((c.output, c.term))
            w = 1.0 if r.rule.weight is None else float(r.rule.weight.value)
            deps = [self._inputs_of(v) + self._formula_inputs(v, term) for v, term, _ in atoms]
            flat = [i for d in deps for i in d]
            if any(i in t.outputs for i in flat):
                continue  # a formula reads an output's value of the evaluation before
            # exact where each input is read once, plainly: else (a derived input, a
            # formula, a disabled input, a block's activation) the reference evaluator
            read_once = len(flat) == len(set(flat)) and r.activation is None and not any(
                t.vars[v].derived is not None or self._formula_inputs(v, term)
                or not getattr(t.vars[v], "enabled", True) for v, term, _ in atoms)
            if read_once:
                norms = (AND_NORMS[r.norm("and", t.and_)],  # the rule's block's own
                         OR_NORMS[r.norm("or", t.or_)])
                hi = self._bounds(r.rule.condition, r, norms)[1] * w
                top = float(np.nan_to_num(hi, nan=0.0))
                if top < self.eps:
                    self._dead(r, mirrors, top, exact=True)
            else:
                sampled.append((k, r, sorted(set(flat), key=t.system.input_names.index), atoms))
        for name, let in t.conditions.items():  # as `fzc check` counts uses
            for var, term, _ in self._atoms(let.expr, None, (name,)):
                self.used.add(self._term_owner(var, term))
        if sampled:
            self._sampled(sampled, mirrors)

    def _term_owner(self, var: str, term: str):
        """(owner, term): the declaration whose parameters the term is."""
        v = self.tables.vars.get(var)
        if v is None:
            return (var, term)
        decl = next(o for o in self.owners if o.name == v.owner)
        if decl.domain is not None and term not in {x.name for x in decl.terms}:
            return (decl.domain, term)
        return (v.owner, term)

    def _atoms(self, e, r, stack):
        """(variable, term, Is node) of every `x is T` a condition reads."""
        e = ir.strip_parens(e)
        if isinstance(e, ir.Is):
            var = r.resolve(e.var) if r is not None else e.var
            if var in self.tables.vars:  # else a disabled output's: 0, it reads nothing
                yield var, e.term, e
        elif isinstance(e, ir.Not):
            yield from self._atoms(e.operand, r, stack)
        elif isinstance(e, (ir.And, ir.Or)):
            for x in e.operands:
                yield from self._atoms(x, r, stack)
        elif isinstance(e, ir.Var) and e.name in self.tables.conditions and e.name not in stack:
            yield from self._atoms(self.tables.conditions[e.name].expr, None, stack + (e.name,))

    def _formula_inputs(self, var: str, term: str) -> Tuple[str, ...]:
        """The inputs that `var is term` reads besides var: a formula's other variables."""
        v = self.tables.vars.get(var)
        t = v.terms.get(term) if v is not None else None
        if t is None or t.kind != term_kinds.FORMULA or t.formula is None:
            return ()
        out: List[str] = []
        for n in sorted(set(ir.names_in(t.formula)) - {"x"}):
            if n in self.tables.vars:
                out.extend(self._inputs_of(n))
            elif n in self.tables.outputs:  # an output's value of the evaluation before
                out.append(n)
        return tuple(dict.fromkeys(out))

    def _inputs_of(self, var: str) -> Tuple[str, ...]:
        v = self.tables.vars.get(var)
        if v is None or v.derived is None:
            return (var,)
        out: List[str] = []

        def walk(e):
            if isinstance(e, ir.Var):
                out.extend(self._inputs_of(e.name) if e.name in self.tables.vars else ())
            elif isinstance(e, ir.Paren):
                walk(e.inner)
            elif isinstance(e, ir.BinOp):
                walk(e.left), walk(e.right)
            elif isinstance(e, ir.Neg):
                walk(e.operand)
            elif isinstance(e, ir.Call):
                for a in e.args:
                    walk(a)

        walk(v.derived.expr)
        return tuple(dict.fromkeys(out))

    def _axis(self, var: str, extra: Iterable[float] = ()) -> np.ndarray:
        lo, hi = self._window(var) or (-1.0, 1.0)
        x = np.linspace(lo, hi, self.grid)
        pk = [p for p in extra if lo <= p <= hi]
        return np.unique(np.concatenate([x, pk])) if pk else x

    def _window(self, var: str) -> Optional[Tuple[float, float]]:
        """The variable's range, finite (`terms.view_range` where an end is infinite)."""
        v = self.tables.vars[var]
        if v.range is None:
            return None
        return term_kinds.view_range(*v.range, v.terms.values())

    def _peaks(self, var: str, term_names) -> List[float]:
        v = self.tables.vars[var]
        w = self._window(var)
        if w is None:
            return []
        return [min(max(_shape(v.terms[n], *w, self.grid, self.fn(v.terms[n]))[0], w[0]), w[1])
                for n in term_names if n in v.terms and self.fn(v.terms[n]) is not None]

    def _knots(self, var: str, term_names) -> List[float]:
        """The terms' own numbers in the variable's window, and the points halfway
        between them: a set narrower than the grid's step (rectangle(7.01, 7.04) on
        [0, 10]) is seen at its corners and its middle, not missed between two points."""
        v = self.tables.vars.get(var)
        w = self._window(var) if v is not None else None
        if w is None:
            return []
        return [p for n in term_names if n in v.terms for p in _term_knots(v.terms[n])
                if w[0] <= p <= w[1]]

    def _bounds(self, e, r, norms):
        """(lowest, highest) strength of a read-once condition over the grid."""
        e = ir.strip_parens(e)
        if isinstance(e, ir.Is):
            var = r.resolve(e.var) if r is not None else e.var
            if var not in self.tables.vars:  # a disabled output's condition: 0; an
                out = self.tables.outputs.get(var)  # enabled one's, its rules' degree
                return (0.0, 1.0) if out is not None and out.enabled else (0.0, 0.0)
            term = self.tables.vars[var].terms[e.term]
            y = self.fn(term)(self._axis(var, self._peaks(var, [e.term])
                                         + self._knots(var, [e.term])))
            y = self._hedge(e.hedges, y)
            return float(np.nanmin(y)), float(np.nanmax(y))
        if isinstance(e, ir.Not):
            lo, hi = self._bounds(e.operand, r, norms)
            return 1.0 - hi, 1.0 - lo
        if isinstance(e, (ir.And, ir.Or)):
            norm = norms[0] if isinstance(e, ir.And) else norms[1]
            b = [self._bounds(x, r, norms) for x in e.operands]
            from ..compile.ref_ops import fold
            return (float(fold(norm, [np.float64(x[0]) for x in b])),
                    float(fold(norm, [np.float64(x[1]) for x in b])))
        if isinstance(e, ir.Var):  # a named condition: the system's norms, not the block's
            from ..compile.ref_ops import AND_NORMS, OR_NORMS

            return self._bounds(self.tables.conditions[e.name].expr, None,
                                (AND_NORMS[self.tables.and_], OR_NORMS[self.tables.or_]))
        return 0.0, 1.0

    def _sampled(self, sampled, mirrors):
        from ..compile.reference import Reference

        ref = Reference(self.system)
        names = list(self.system.input_names)
        mid = np.array([0.5 * sum(self._window(n)) if self._window(n) else 0.0
                        for n in names])
        for k, r, inputs, atoms in sampled:
            d = len(inputs)
            g = max(2, min(self.grid, int(_SAMPLE_BUDGET ** (1.0 / d)))) if d else 1
            axes = []
            for n in inputs:
                lo, hi = self._window(n) or (-1.0, 1.0)
                tested = [t for var, t, _ in atoms if var == n]
                pk = [p for p in self._peaks(n, tested) + self._knots(n, tested)
                      if lo <= p <= hi]
                axes.append(np.unique(np.concatenate([np.linspace(lo, hi, g), pk])))
            sampled_rows = d and math.prod(len(a) for a in axes) > 2 * _SAMPLE_BUDGET
            if sampled_rows:
                # too many peaks for a product grid: points drawn from it (fixed seed)
                pick = np.random.default_rng(0)
                X = np.tile(mid, (_SAMPLE_BUDGET, 1))
                for n, ax in zip(inputs, axes):
                    X[:, names.index(n)] = ax[pick.integers(0, len(ax), _SAMPLE_BUDGET)]
            elif d:
                mesh = np.meshgrid(*axes, indexing="ij")
                X = np.tile(mid, (mesh[0].size, 1))
                for n, col in zip(inputs, mesh):
                    X[:, names.index(n)] = col.ravel()
            else:
                X = mid[None, :]
            s = ref.firing(X)[:, k]
            top = float(np.nanmax(s)) if np.isfinite(s).any() else 0.0
            if top < self.eps:
                self._dead(r, mirrors, top, exact=False, points=X.shape[0],
                           drawn=bool(sampled_rows))

    def _dead(self, r, mirrors, top, exact, points=0, drawn=False):
        where = ("over the ranges of its inputs" if exact
                 else f"on {points} points drawn from a grid over its inputs" if drawn
                 else f"on a grid of {points} points over its inputs")
        if r.block in mirrors:
            mir = mirrors[r.block]
            msg = (f"rule {r.label} (mirror '{mir.name}' of rule "
                   f"{r.label.split('.', 1)[1]}) never fires: its strength stays below "
                   f"{self.eps:g} {where} (at most {_fmt(top)})")
            span = mir.name_span or mir.span
        else:
            msg = (f"rule {r.label} never fires: its strength stays below {self.eps:g} "
                   f"{where} (at most {_fmt(top)})")
            span = r.rule.label_span or r.rule.span
        self.warn("never_fires", msg, span, hint="move its sets toward values the inputs take")

    # ------------------------------------------------------------ unused
    def unused(self):
        for o in self.owners:
            for t in o.terms:
                if (o.name, t.name) not in self.used:
                    self.warn("unused", f"set '{t.name}' of '{o.name}' is used by no rule",
                              t.name_span or t.span)
        if self.system.kind == "mamdani":
            for out in self.system.outputs:
                for t in out.terms:
                    if (out.name, t.name) not in self.used:
                        self.warn("unused",
                                  f"set '{t.name}' of output '{out.name}' is concluded by no rule",
                                  t.name_span or t.span)

    def run(self) -> List[Finding]:
        self.similar()
        self.gaps()
        self.rules()
        self.unused()
        return sorted(self.found, key=lambda f: (f.diagnostic.line, f.diagnostic.col,
                                                 KINDS.index(f.kind)))


def _beside(v: float, level: float) -> str:
    """v with enough digits that it does not read as equal to level when it is not
    (a distance of 0.09996 below a cutoff of 0.1 is not '0.1')."""
    for digits in range(3, 10):
        t = f"{v:.{digits}g}"
        if v == level or float(t) != level:
            return t
    return f"just {'under' if v < level else 'over'} {level:g}"  # a rounding's width off


def _below(v: float, level: float) -> str:
    """v with enough digits that it does not read as reaching level."""
    for digits in range(3, 10):
        t = f"{v:.{digits}g}"
        if float(t) < level:
            return t
    return repr(v)


def _interval(a: float, b: float, span: float) -> Tuple[str, str]:
    """The ends of a stretch, rounded to a millionth of the range, with enough digits
    to tell them apart and to place them within a hundredth of the stretch (a range
    far from 0, [1000, 1001], needs more than three)."""
    q = 1e-6 * span
    a, b = (round(v / q) * q + 0.0 for v in (a, b))
    step = max(1e-2 * ((b - a) if b > a else span), q)
    big = max(abs(a), abs(b))
    least = 3 if big <= step else min(15, max(3, math.ceil(math.log10(big / step))))
    for digits in range(least, 16):
        sa, sb = f"{a:.{digits}g}", f"{b:.{digits}g}"
        if sa != sb or a == b:
            break
    return sa, sb


def _crossing(f, inside, outside, level, iters=40):
    """The point between a covered x (`inside`) and an uncovered one where f crosses level."""
    a, b = float(inside), float(outside)
    for _ in range(iters):
        mid = 0.5 * (a + b)
        if f(np.array([mid]))[0] >= level:
            a = mid
        else:
            b = mid
    return 0.5 * (a + b)


# ---------------------------------------------------------------- API


def lint_system(module, system: Optional[str] = None, *, delta_th: float = DELTA_TH,
                rho_cutoff: float = RHO_CUTOFF, coverage: float = COVERAGE, grid: int = GRID,
                epsilon: float = EPSILON) -> List[Finding]:
    """The findings for one system of a loaded fzc.Module, in source order."""
    s = module.system(system)
    # a grid of NaN or 0 degrees (a set whose degree underflows) is a finding, and
    # numpy's RuntimeWarnings about it only noise on stderr
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return _Linter(module, s, delta_th, rho_cutoff, coverage, grid, epsilon).run()


def lint_counts(module, system: Optional[str] = None, **options) -> Dict[str, int]:
    """How many findings of each kind (KINDS) one system has; `fzc tune` prints them."""
    counts = {k: 0 for k in KINDS}
    for f in lint_system(module, system, **options):
        counts[f.kind] += 1
    return counts


_WORDS = {"similar": ("similar pair", "similar pairs"),
          "gap": ("coverage gap", "coverage gaps"),
          "never_fires": ("rule that never fires", "rules that never fire"),
          "unused": ("unused set", "unused sets")}


def format_counts(counts: Dict[str, int]) -> str:
    """'2 similar pairs, 0 coverage gaps, 1 rule that never fires, 0 unused sets'."""
    return ", ".join(f"{counts.get(k, 0)} {_WORDS[k][counts.get(k, 0) != 1]}" for k in KINDS)


# ---------------------------------------------------------------- CLI


@click.command(name="lint")
@click.argument("files", nargs=-1, required=True, type=click.Path())
@click.option("-s", "--system", "system_name", help="Only this system (each FILE must have it).")
@click.option("--delta-th", type=FiniteFloatRange(0, 1), default=DELTA_TH, show_default=True,
              help="Overlap (eq 18) above which two sets are reported as alike.")
@click.option("--rho-cutoff", type=FiniteFloatRange(min=0), default=RHO_CUTOFF, show_default=True,
              help="Distance (eq 16, range normalised to [0, 1]) under which two sets are alike.")
@click.option("--coverage", type=FiniteFloatRange(0, 1), default=COVERAGE, show_default=True,
              help="Membership some set must reach at every point of a range.")
@click.option("--grid", type=click.IntRange(2, MAX_GRID), default=GRID, show_default=True,
              help="Points per input range for coverage and rule firing.")
@click.option("--epsilon", type=FiniteFloatRange(0, 1), default=EPSILON, show_default=True,
              help="Strength under which a rule counts as not firing.")
def lint(files, system_name, delta_th, rho_cutoff, coverage, grid, epsilon):
    """Report sets that are hard to tell apart, coverage gaps, rules that never fire
    and unused sets: exit 0 when clean, 1 when anything is found, 2 on bad input."""
    from ..cliutil import echo_diags, expand_paths, guarded
    from ..module import load

    @guarded(2)
    def go():
        bad = found = 0
        for f in expand_paths(files):
            try:
                m = load(f)
                systems = [m.system(system_name)] if system_name else list(m.systems)
                findings = []
                for s in systems:
                    findings += lint_system(m, s.name, delta_th=delta_th,
                                            rho_cutoff=rho_cutoff, coverage=coverage,
                                            grid=grid, epsilon=epsilon)
            except FzError as e:
                echo_diags(e.diagnostics)
                bad += 1
                continue
            echo_diags([x.diagnostic for x in findings], err=False)
            counts = {k: sum(x.kind == k for x in findings) for k in KINDS}
            n = len(findings)
            found += n
            click.echo(f"{f}: {n} finding{'s' if n != 1 else ''} ({format_counts(counts)})"
                       if n else f"{f}: clean")
        sys.exit(2 if bad else 1 if found else 0)

    go()
