"""The reference evaluator: docs/semantics.md in plain numpy, slow and plain.

Every construct of the language is evaluated here the way the spec states it,
so the compiled kernels (and anything else) can be tested against it. It is
vectorised over the N input rows and loops over rules, terms and outputs.

    ref = Reference(system)          # resolves every name now (FzError if not)
    ref.batch(X)                     # (N, n_inputs) -> (N, n_outputs)
    ref(x)                           # one input vector -> (n_outputs,)
    ref.firing(X)                    # (N, n_rules), rules in expanded order

Order of evaluation for a batch:
1. inputs, clipped to their range where they say `clip: yes`;
2. derived inputs, in declaration order, from the (clipped) inputs;
3. each rule's firing strength: its condition (norms, hedges, named
   conditions) times its weight; blocks and mirrors resolve their aliases;
   where a condition reads an output's degree (`y is T`), rule after rule in
   fuzzylite's order, each concluding its terms' degrees for the next
   (`_in_order`, docs/semantics.md *Conditions on outputs*);
4. each output, in declared order (a formula reads those computed before it
   as of this evaluation), from the rules that conclude it (TSK weighted
   average/sum, Mamdani aggregate and defuzzify, a Mamdani formula term that
   reads more than x on the grid row by row, classify winner/weighted), `default` where
   nothing fires, then clipped to the output range (`clip: yes`, the default).
5. an output with `hold: yes`: NaN where it would be its default (nothing
   fires) or NaN, then the value it took last: with held outputs `batch`
   evaluates the rows one after the other, carrying a state (output name ->
   value; before the first row the defaults), which the caller may pass
   (`batch(X, state)`, updated in place) to continue from an earlier batch.
Classification outputs give the class index (winner) or the strength-weighted
mean index, as floats. NaN inputs propagate to NaN outputs.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from .. import ir, terms
from .ref_ops import AND_NORMS, DEFUZZIFIERS, FUNCTIONS, HEDGES, OR_NORMS, apply_hedges, fold
from .ref_rules import ExpandedRule, expand_rules
from .ref_tables import Tables, err

_BINOPS = {"+": np.add, "-": np.subtract, "*": np.multiply, "/": np.divide}


class _Batch:
    """The values of one batch: variables, memberships and named conditions."""

    def __init__(self, n: int, values: dict, xin: np.ndarray):
        self.n = n
        self.values = values      # variable name -> (N,)
        self.xin = xin            # (N, n_inputs), clipped: what linear terms read
        self.memberships = {}     # (variable, term) -> (N,)
        self.conditions = {}      # named condition -> (N,)
        self.outputs = {}         # outputs computed so far (formula terms read them)
        self.off = None           # (N, rules): rules a block's activation leaves out
        self.degrees = {}         # (output, term) -> (degree, concluded) so far (*Rules*)
        self.prev = {}            # outputs formulas read as of the evaluation before


class Reference:
    """A slow, obviously correct evaluator of one `ir.System`."""

    def __init__(self, system: ir.System):
        self.system = system
        self.tables = t = Tables(system)
        self.inputs = tuple(system.input_names)
        self.outputs = tuple(system.output_names)
        self.rules = tuple(expand_rules(system))
        self.labels = tuple(r.label for r in self.rules)
        self._and = AND_NORMS[t.and_]
        self._or = OR_NORMS[t.or_]
        self._implication = AND_NORMS[t.implication]
        self._aggregation = OR_NORMS[t.aggregation]
        self._check_consequents()
        # rules whose conditions read an output's degree are evaluated in order
        self.reads_degrees = any(_reads_degree(r.rule.condition, r, self.tables)
                                 for r in self.rules)
        # outputs that formulas read before they are computed: the evaluation before's
        self.previous = _read_before(t, self.outputs)
        # resolve every name, term and function once, on a dummy row, so a bad
        # system fails here rather than on first use
        self._evaluate(np.zeros((1, len(self.inputs))), every_condition=True)

    # ------------------------------------------------------------ public
    @property
    def holds(self) -> bool:
        """True when an output says `hold: yes`, or a formula reads an output's value
        of the evaluation before (rows then depend on the rows before)."""
        return any(o.hold for o in self.tables.outputs.values()) or bool(self.previous)

    def initial_state(self) -> dict:
        """The held outputs' values before the first row: their defaults; and
        ("prev", name) of each output a formula reads as of the evaluation before:
        NaN (fuzzylite's value of an output not computed yet)."""
        state = {o.name: o.default for o in self.tables.outputs.values() if o.hold}
        state.update({("prev", n): np.nan for n in self.previous})
        return state

    def batch(self, X, state=None) -> np.ndarray:
        """(N, n_inputs) -> (N, n_outputs). With held outputs the rows are
        evaluated one after the other, each held output starting from `state`
        (name -> value; default: initial_state()), which is updated in place."""
        if not self.holds:
            return self._evaluate(X)[1]
        X = np.asarray(X, dtype=float)
        if X.ndim != 2 or X.shape[1] != len(self.inputs):
            raise ValueError(f"expected an (N, {len(self.inputs)}) array, got shape {X.shape}")
        state = self.initial_state() if state is None else state
        Y = np.empty((X.shape[0], len(self.outputs)))
        for i in range(X.shape[0]):
            Y[i] = self._evaluate(X[i:i + 1], prev=state)[1][0]
            for j, name in enumerate(self.outputs):
                if name in state:
                    state[name] = float(Y[i, j])
                if ("prev", name) in state:
                    state[("prev", name)] = float(Y[i, j])
        return Y

    def __call__(self, x) -> np.ndarray:
        """One input vector (or a mapping input name -> value) -> (n_outputs,)."""
        if isinstance(x, Mapping):
            missing = [n for n in self.inputs if n not in x]
            if missing:
                raise ValueError(f"no value for input(s) {', '.join(missing)}")
            x = [x[n] for n in self.inputs]
        x = np.asarray(x, dtype=float)
        if x.shape != (len(self.inputs),):
            raise ValueError(f"expected {len(self.inputs)} input values, got shape {x.shape}")
        return self.batch(x[None, :])[0]

    def firing(self, X) -> np.ndarray:
        """(N, n_inputs) -> (N, n_rules): each rule's degree times its weight."""
        return self._evaluate(X)[0]

    # ------------------------------------------------------------ checks
    def _check_consequents(self):
        outs = self.tables.outputs
        for r in self.rules:
            for name in r.negate:
                o = outs.get(name)
                if o is None:
                    raise err(f"mirror '{r.block}' negates '{name}', which is not an output")
                if o.kind != "tsk":
                    raise err(f"mirror '{r.block}' negates '{name}': only TSK outputs have "
                              f"coefficients to negate")
            for c in r.rule.consequents:
                o = outs.get(c.output)
                if o is None:
                    raise err(f"rule {r.label}: '{c.output}' is not an output", c.span)
                if isinstance(c, ir.Assign):
                    if o.kind != "tsk":
                        raise err(f"rule {r.label}: '{c.output} = ...' is for TSK outputs; "
                                  f"write '{c.output} is ...'", c.span)
                    continue
                if o.kind == "class":
                    if c.term not in o.classes:
                        raise err(f"rule {r.label}: '{c.term}' is not a class of '{o.name}'",
                                  c.term_span or c.span)
                    if c.hedges:
                        raise err(f"rule {r.label}: a class label takes no hedge", c.span)
                    continue
                if c.term not in o.terms:
                    raise err(f"rule {r.label}: output '{o.name}' has no term '{c.term}'",
                              c.term_span or c.span)
                for h in c.hedges:
                    if h not in HEDGES:
                        raise err(f"unknown hedge '{h}'", c.span)

    # ------------------------------------------------------------ evaluation
    def _evaluate(self, X, every_condition=False, prev=None):
        X = np.asarray(X, dtype=float)
        if X.ndim != 2 or X.shape[1] != len(self.inputs):
            raise ValueError(f"expected an (N, {len(self.inputs)}) array, got shape {X.shape}")
        with np.errstate(all="ignore"):
            b = self._variables(X)
            start = self.initial_state() if prev is None else prev
            b.prev = {n: np.full(b.n, start[("prev", n)]) for n in self.previous}
            if every_condition:
                for name in self.tables.conditions:
                    self._named(name, b, ())
            W = np.empty((X.shape[0], len(self.rules)))
            if self.reads_degrees:
                b.off = self._in_order(W, b)
            else:
                for k, r in enumerate(self.rules):
                    W[:, k] = self._degree(k, b)
                if any(r.activation is not None for r in self.rules):
                    W, b.off = activate(self.rules, W)
            Y = np.empty((X.shape[0], len(self.outputs)))
            prev = self.initial_state() if prev is None else prev
            for j, name in enumerate(self.outputs):
                o = self.tables.outputs[name]
                Y[:, j] = self._output(o, W, b)
                if o.hold:  # `hold: yes`: held where nothing fired (NaN below) or NaN
                    Y[:, j] = np.where(np.isnan(Y[:, j]), prev[name], Y[:, j])
                elif o.nan_default:  # `nan_default: yes`: a NaN value is the default too
                    Y[:, j] = np.where(np.isnan(Y[:, j]), o.default, Y[:, j])
                b.outputs[name] = Y[:, j]
        return W, Y

    def _degree(self, k, b):
        """Rule k's degree: its condition times its weight."""
        r = self.rules[k]
        w = 1.0 if r.rule.weight is None else float(r.rule.weight.value)
        return self._condition(r.rule.condition, r, b, ()) * w

    def _in_order(self, W, b):
        """Every rule's degree into W (N, R), in fuzzylite's order, for rules whose
        conditions read an output's degree (`y is T`, docs/semantics.md *Rules*):
        block after block; in a block with no activation, `first`, `threshold`
        (rule order) or `last` (backwards) each rule is concluded (activated or
        not) before the next one is read; with `highest`, `lowest`,
        `proportional` every rule of the block is read first. Returns where the
        activations leave rules out (None: no activation)."""
        rules = self.rules
        off = np.zeros(W.shape, dtype=bool) if any(
            r.activation is not None for r in rules) else None
        k = 0
        while k < len(rules):
            j = k
            while j < len(rules) and rules[j].block == rules[k].block:
                j += 1
            act = rules[k].activation
            if act is None:
                for c in range(k, j):
                    W[:, c] = self._degree(c, b)
                    self._conclude(c, W[:, c], None, b)
            elif act[0] in ("first", "last", "threshold"):
                name, n, cmp, thr = act
                count = np.zeros(b.n)
                for c in (range(k, j) if name != "last" else reversed(range(k, j))):
                    d = self._degree(c, b)
                    if name == "threshold":
                        on = _COMPARE[cmp](d, thr)
                    else:
                        on = (count < n) & (d > 0.0) & (d >= thr)
                        count = count + on
                    W[:, c] = np.where(on, d, 0.0)
                    off[:, c] = ~on
                    self._conclude(c, W[:, c], on, b)
            else:
                for c in range(k, j):
                    W[:, c] = self._degree(c, b)
                W[:, k:j], off[:, k:j] = activate(rules[k:j], W[:, k:j])
                for c in range(k, j):
                    self._conclude(c, W[:, c], ~off[:, c], b)
            k = j
        return off

    def _conclude(self, k, w, on, b):
        """Rule k concludes its terms with degree w where `on` (None: every row):
        each `y is T` of a numeric output (a mirror's negated ones apart) joins
        T's degree so far with the output's aggregation (a TSK or Tsukamoto
        output without one: unbounded_sum), from the first conclusion's degree
        (fuzzylite's grouped activation degree). The degree is the rule's,
        hedged as the conclusion hedges it (TSK, Tsukamoto, `hedges: strength`)."""
        r = self.rules[k]
        for c in r.rule.consequents:
            o = self.tables.outputs[c.output]
            if not isinstance(c, ir.IsTerm) or o.kind == "class" or c.output in r.negate:
                continue
            hedged = o.kind != "mamdani" or self.tables.hedges == "strength"
            d = apply_hedges(c.hedges, w) if hedged else w
            on_ = np.ones(b.n, dtype=bool) if on is None else on
            key = (c.output, c.term)
            if key not in b.degrees:
                b.degrees[key] = (np.where(on_, d, 0.0), on_)
                continue
            v, seen = b.degrees[key]
            both = OR_NORMS[o.aggregation or "unbounded_sum"](v, d)
            b.degrees[key] = (np.where(on_, np.where(seen, both, d), v), seen | on_)

    def _variables(self, X) -> _Batch:
        t = self.tables
        values = {}
        cols = []
        for j, name in enumerate(self.inputs):
            v = self._clipped(t.vars[name], X[:, j].copy())
            values[name] = v
            cols.append(v)
        xin = np.stack(cols, axis=1) if cols else np.zeros((X.shape[0], 0))
        for let in t.derived:
            v = np.broadcast_to(self._arith(let.expr, values, X.shape[0]), (X.shape[0],))
            values[let.name] = self._clipped(t.vars[let.name], np.array(v, dtype=float))
        return _Batch(X.shape[0], values, xin)

    @staticmethod
    def _clipped(var, v):
        if var.clip:
            lo, hi = var.range
            v = np.where(np.isnan(v), v, np.minimum(np.maximum(v, lo), hi))
        return v

    def _arith(self, e, values, n):
        """A derived input's arithmetic expression, over variables computed so far."""
        if isinstance(e, ir.Paren):
            return self._arith(e.inner, values, n)
        if isinstance(e, ir.Lit):
            return np.full(n, float(e.value.value))
        if isinstance(e, ir.Var):
            if e.name in values:
                return values[e.name]
            if e.name in self.tables.conditions:
                raise err(f"'{e.name}' is a condition, not a number", e.span)
            if e.name in self.tables.vars:
                raise err(f"'{e.name}' is used before it is defined", e.span)
            raise err(f"unknown name '{e.name}'", e.span)
        if isinstance(e, ir.BinOp):
            op = _BINOPS.get(e.op)
            if op is None:
                raise err(f"unknown operator '{e.op}'", e.op_span or e.span)
            return op(self._arith(e.left, values, n), self._arith(e.right, values, n))
        if isinstance(e, ir.Neg):
            return -self._arith(e.operand, values, n)
        if isinstance(e, ir.Call):
            spec = FUNCTIONS.get(e.func)
            if spec is None:
                raise err(f"unknown function '{e.func}'", e.span)
            f, arity = spec
            if (arity is None and not e.args) or (arity is not None and len(e.args) != arity):
                want = "one or more" if arity is None else str(arity)
                raise err(f"{e.func} takes {want} argument(s), not {len(e.args)}", e.span)
            return f(*[self._arith(a, values, n) for a in e.args])
        raise err("a derived input is arithmetic (+ - * /, numbers, inputs, functions), "
                  "not a condition", getattr(e, "span", None))

    def _condition(self, e, rule, b, stack):
        """A condition's degree (N,). `rule` resolves aliases (None: global scope)."""
        if isinstance(e, ir.Paren):
            return self._condition(e.inner, rule, b, stack)
        if isinstance(e, ir.Is):
            name = rule.resolve(e.var) if rule is not None else e.var
            var = self.tables.vars.get(name)
            if var is not None and not var.enabled:  # a disabled input: 0, hedges and all
                return np.zeros(b.n)
            out = self.tables.outputs.get(name) if var is None else None
            if out is not None and not out.enabled:  # a disabled output: 0, as fuzzylite
                return np.zeros(b.n)
            if out is not None and out.kind != "class" and e.term in out.terms:
                # the degree the rules concluded before this one gave `out is T`
                if rule is None:
                    raise err(f"a named condition cannot read output '{name}': its degree "
                              f"is the rules' before the one that reads it", e.span)
                got = b.degrees.get((name, e.term))
                return apply_hedges(self._hedges(e), np.zeros(b.n) if got is None else got[0])
            return apply_hedges(self._hedges(e), self._membership(name, e, b))
        if isinstance(e, ir.Not):
            return 1.0 - self._condition(e.operand, rule, b, stack)
        if isinstance(e, ir.And):
            f = self._and if rule is None else AND_NORMS[rule.norm("and", self.tables.and_)]
            return fold(f, [self._condition(x, rule, b, stack) for x in e.operands])
        if isinstance(e, ir.Or):
            f = self._or if rule is None else OR_NORMS[rule.norm("or", self.tables.or_)]
            return fold(f, [self._condition(x, rule, b, stack) for x in e.operands])
        if isinstance(e, ir.Var):
            if e.name in self.tables.conditions:
                return self._named(e.name, b, stack)
            raise err(f"'{e.name}' is not a named condition", e.span)
        raise err("expected a condition (`x is T`, and, or, not, a named condition)",
                  getattr(e, "span", None))

    def _named(self, name, b, stack):
        """A named condition, evaluated once per batch in the global scope."""
        if name in b.conditions:
            return b.conditions[name]
        if name in stack:
            raise err(f"condition '{name}' refers to itself ({' -> '.join(stack + (name,))})",
                      self.tables.conditions[name].span)
        v = self._condition(self.tables.conditions[name].expr, None, b, stack + (name,))
        b.conditions[name] = v
        return v

    @staticmethod
    def _hedges(e):
        for h in e.hedges:
            if h not in HEDGES:
                raise err(f"unknown hedge '{h}'", e.span)
        return e.hedges

    def _membership(self, name, e, b):
        var = self.tables.vars.get(name)
        if var is None:
            what = "an output" if name in self.tables.outputs else (
                "a condition" if name in self.tables.conditions else "not an input")
            raise err(f"'{e.var}'" + (f" (bound to '{name}')" if name != e.var else "")
                      + f" is {what}; `x is T` needs an input, a derived input or an alias",
                      e.var_span or e.span)
        term = var.terms.get(e.term)
        if term is None:
            raise err(f"'{name}' has no term '{e.term}'", e.term_span or e.span)
        if term.kind in terms.OUTPUT_ONLY:
            raise err(f"{term.kind}(...) is a TSK output term, not a membership function",
                      e.term_span or e.span)
        key = (name, e.term)
        if key not in b.memberships:
            x = b.values[name]
            if term.kind == "formula":  # outputs: the evaluation before's values
                b.memberships[key] = self._formula(term, {**b.prev, **b.values, "x": x}, x)
            else:
                b.memberships[key] = _mu(term, x)
        return b.memberships[key]

    def _formula(self, term, env, x=None):
        """A formula term's value over `env` (name -> array); NaN where x is NaN."""
        n = len(next(iter(env.values()))) if env else 1
        v = np.broadcast_to(np.asarray(self._arith(term.formula, env, n), dtype=float), (n,))
        return v if x is None else np.where(np.isnan(x), np.nan, v)

    # ------------------------------------------------------------ outputs
    def _concluding(self, name):
        """(rule index, expanded rule, consequent) for every consequent of `name`."""
        for k, r in enumerate(self.rules):
            for c in r.rule.consequents:
                if c.output == name:
                    yield k, r, c

    def _output(self, o, W, b):
        if o.kind == "tsk":
            return self._tsk(o, W, b)
        if o.kind == "tsukamoto":
            return self._tsukamoto(o, W, b.off)
        if o.kind == "mamdani":
            return self._mamdani(o, W, b)
        return self._classify(o, W)

    @staticmethod
    def _strength(W, k, c):
        """Rule k's strength for consequent c: hedges in a TSK or Tsukamoto
        conclusion apply to the rule's strength."""
        return apply_hedges(getattr(c, "hedges", ()), W[:, k])

    def _finish(self, o, value, empty):
        """Clip a computed value to the range (clip: yes), then `default` where
        nothing fired. NaN stays NaN."""
        if o.clip:
            lo, hi = o.range
            value = np.where(np.isnan(value), value, np.minimum(np.maximum(value, lo), hi))
        return np.where(empty, _default(o), value)

    def _shares(self, o, W, off):
        """(k, r, c, w, on) of each share of output o: each conclusion's, w its
        strength (hedged) and on where its rule is activated; with the output's
        own `aggregation:` the conclusions of one term (negated ones apart) are
        one share, w the aggregation of their strengths in rule order (where
        activated), on where any of them is, (k, r, c) the first's."""
        shares, group = [], {}
        for k, r, c in self._concluding(o.name):
            w = self._strength(W, k, c)
            on = np.ones(W.shape[0], dtype=bool) if off is None else ~off[:, k]
            key = (c.term, o.name in r.negate) if isinstance(c, ir.IsTerm) else None
            if o.aggregation is None or key is None or key not in group:
                if key is not None:
                    group[key] = len(shares)
                shares.append([k, r, c, np.where(on, w, 0.0), on])
                continue
            sh = shares[group[key]]
            both = OR_NORMS[o.aggregation](sh[3], w)
            sh[3] = np.where(on, np.where(sh[4], both, w), sh[3])
            sh[4] = sh[4] | on
        return shares

    def _tsk(self, o, W, b):
        num = np.zeros(b.n)
        den = np.zeros(b.n)
        for k, r, c, w, on in self._shares(o, W, b.off):
            z = self._tsk_value(o, r, c, b, w)
            # a rule its block does not activate takes no part
            z, w = np.where(on, z, 0.0), np.where(on, w, 0.0)
            num = num + w * z
            den = den + w
        value = num / den if o.defuzzify == "weighted_average" else num
        return self._finish(o, value, den == 0.0)

    def _tsukamoto(self, o, W, off=None):
        """sum(w z) / sum(w) (tsukamoto_sum: sum(w z)), z the point where the
        rule's (monotonic) term has membership w; a rule of strength 0 takes no part."""
        num = np.zeros(W.shape[0])
        den = np.zeros(W.shape[0])
        for k, r, c, w, on in self._shares(o, W, off):
            t = o.terms[c.term]
            w = np.where(on, w, 0.0)
            z = terms.tsukamoto(t.kind, w, t.args, _height(t))
            num = num + np.where(w == 0.0, 0.0, w * z)
            den = den + w
        value = num / den if o.defuzzify == "tsukamoto" else num
        return self._finish(o, value, den == 0.0)

    def _tsk_value(self, o, r: ExpandedRule, c, b, w=None):
        """A TSK consequent's value z (N,), negated when a mirror says so; a
        membership term's is its membership of the share's strength w (fuzzylite)."""
        if isinstance(c, ir.Assign):
            z = np.zeros(b.n)
            for lt in c.terms:
                if lt.var is None:
                    z = z + float(lt.coef.value)
                    continue
                name = r.resolve(lt.var)
                if name not in b.values:
                    raise err(f"rule {r.label}: '{lt.var}' is not an input", lt.var_span or lt.span)
                z = z + float(lt.coef.value) * b.values[name]
        else:
            t = o.terms[c.term]
            if t.kind == "formula":  # x: the share's strength
                z = self._formula(t, {**b.prev, **b.values, **b.outputs,
                                      **({} if w is None else {"x": w})})
            elif t.kind == "constant":
                z = np.full(b.n, float(t.args[0].value))
            elif t.kind not in terms.OUTPUT_ONLY:
                z = _mu(t, w)
            else:
                try:
                    z = terms.linear_value(t.args, b.xin)
                except ValueError as e:
                    raise err(f"output '{o.name}', term '{t.name}': {e}", t.span)
        return -z if o.name in r.negate else z

    def _mamdani(self, o, W, b):
        lo, hi = o.range
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
            # an infinite or one-point range: never defuzzified (fuzzylite's NaN), the default
            return np.full(W.shape[0], _default(o))
        R = o.resolution
        # the grid lo + (i + 0.5) dx, dx = (hi - lo) / R computed first (as
        # fuzzylite does): the rounding decides ties on a plateau (mom, som, lom)
        y = lo + (np.arange(R) + 0.5) * ((hi - lo) / R)
        agg = None
        aggregation = OR_NORMS[o.aggregation]
        for k, r, c in self._concluding(o.name):
            t = o.terms[c.term]
            if t.kind == "formula" and set(ir.names_in(t.formula)) - {"x"}:
                mu = self._row_grid(t, y, b)  # (N, R): it reads the row's values
            else:
                mu = self._formula(t, {"x": y}, y) if t.kind == "formula" else _mu(t, y)
            w = W[:, k]
            if self.tables.hedges == "strength":  # `hedges: strength`: on the rule's degree
                w, m = apply_hedges(c.hedges, w), mu
            else:
                m = apply_hedges(c.hedges, mu)
            imp = AND_NORMS[r.norm("implication", self.tables.implication)]
            part = imp(w[:, None], m if m.ndim == 2 else m[None, :])
            # the aggregate starts at 0 (fuzzylite's): the same as the first part
            # where it lies in [0, 1], not where a formula, a height > 1 or a
            # discrete degree leaves it (max(0, -inf) = 0, bounded_sum(0, 2) = 1)
            agg = aggregation(np.zeros_like(part) if agg is None else agg, part)
        if agg is None:
            return np.full(W.shape[0], _default(o))
        value = DEFUZZIFIERS[o.defuzzify](y, agg)
        value = np.where(np.isnan(agg).any(axis=1), np.nan, value)
        return self._finish(o, value, np.all(agg == 0.0, axis=1))

    def _row_grid(self, t, y, b):
        """A Mamdani output's formula term that reads more than x, on the grid y
        (R,) for each row (N, R): x the grid point, the inputs and derived inputs
        the row's, an output declared before its own its value of this
        evaluation, its own and later ones their values of the evaluation before."""
        R = len(y)
        env = {n: np.repeat(v, R) for n, v in {**b.prev, **b.values, **b.outputs}.items()}
        env["x"] = np.tile(y, b.n)
        return self._formula(t, env, env["x"]).reshape(b.n, R)

    def _classify(self, o, W):
        K = len(o.classes)
        strength = [None] * K
        for k, r, c in self._concluding(o.name):
            i = o.classes.index(c.term)
            w = W[:, k]
            strength[i] = w if strength[i] is None else self._aggregation(strength[i], w)
        S = np.stack([np.zeros(W.shape[0]) if s is None else s for s in strength], axis=1)
        if self.tables.classify == "winner":
            value = np.argmax(S, axis=1).astype(float)
        else:
            value = S @ np.arange(K, dtype=float) / S.sum(axis=1)
        value = np.where(np.isnan(S).any(axis=1), np.nan, value)
        return np.where(np.all(S == 0.0, axis=1), o.default, value)


_COMPARE = {"lt": np.less, "le": np.less_equal, "eq": np.equal, "ne": np.not_equal,
            "ge": np.greater_equal, "gt": np.greater}


def activate(rules, W):
    """A block's `activation:` (fuzzylite's, rule by rule in each row): the rules'
    degrees W (N, R) with those it leaves out at 0, and where it leaves them out
    (N, R). Each block's (or mirror's) rules are one group; a NaN degree is never
    activated (fuzzylite compares it), unlike general, which keeps it."""
    W = W.copy()
    off = np.zeros(W.shape, dtype=bool)
    k = 0
    while k < len(rules):
        j = k
        while j < len(rules) and rules[j].block == rules[k].block:
            j += 1
        act = rules[k].activation
        if act is not None:
            cols = list(range(k, j))
            D = W[:, k:j]
            name, n, cmp, thr = act
            on = np.zeros(D.shape, dtype=bool)
            if name in ("first", "last"):
                count = np.zeros(D.shape[0])
                order = range(len(cols)) if name == "first" else reversed(range(len(cols)))
                for c in order:
                    ok = (count < n) & (D[:, c] > 0.0) & (D[:, c] >= thr)
                    on[:, c] = ok
                    count = count + ok
            elif name in ("highest", "lowest"):
                pos = D > 0.0  # NaN is not
                for c in range(len(cols)):
                    rank = np.zeros(D.shape[0])
                    for i in range(len(cols)):
                        if i == c:
                            continue
                        before = D[:, i] > D[:, c] if name == "highest" else D[:, i] < D[:, c]
                        if i < c:
                            before = before | (D[:, i] == D[:, c])
                        rank = rank + (pos[:, i] & before)
                    on[:, c] = pos[:, c] & (rank < n)
            elif name == "proportional":
                on = D > 0.0
                total = np.zeros(D.shape[0])
                for c in range(len(cols)):  # in rule order, as fuzzylite adds them
                    total = total + np.where(on[:, c], D[:, c], 0.0)
                D = np.where(on, D / np.where(total > 0.0, total, 1.0)[:, None], D)
            else:  # threshold
                on = _COMPARE[cmp](D, thr)
            W[:, k:j] = np.where(on, D, 0.0)
            off[:, k:j] = ~on
        k = j
    return W, off


def _read_before(tables, outputs) -> tuple:
    """The outputs a formula reads before they are computed, in output order: any
    an input's (domain's, derived input's) formula reads, and those a TSK or
    Mamdani output's formula reads that are its own or declared after it
    (fuzzylite's Function reads their values of the evaluation before)."""
    read = set()
    for v in tables.vars.values():
        for t in v.terms.values():
            if t.kind == "formula" and t.formula is not None:
                read |= {n for n in ir.names_in(t.formula) if n in outputs}
    for j, name in enumerate(outputs):
        for t in tables.outputs[name].terms.values():
            if t.kind == "formula" and t.formula is not None and \
                    tables.outputs[name].kind in ("tsk", "mamdani"):
                read |= {n for n in ir.names_in(t.formula) if n in outputs[j:]}
    return tuple(n for n in outputs if n in read)


def _reads_degree(e, r, tables) -> bool:
    """True when condition e (of expanded rule r) reads an enabled numeric output's
    degree, `y is T` (directly: a named condition may not)."""
    e = ir.strip_parens(e)
    if isinstance(e, ir.Is):
        o = tables.outputs.get(r.resolve(e.var))
        return o is not None and o.enabled and o.kind != "class"
    if isinstance(e, ir.Not):
        return _reads_degree(e.operand, r, tables)
    if isinstance(e, (ir.And, ir.Or)):
        return any(_reads_degree(x, r, tables) for x in e.operands)
    return False


def _default(o) -> float:
    """What an output is where no rule fires, before `hold`: a held output is
    NaN there (then the previous value), any other its `default`."""
    return np.nan if o.hold else o.default


def _height(term) -> float:
    return 1.0 if term.height is None else float(term.height.value)


def _mu(term, x):
    """A term's membership of x, times its height (`H*kind(...)`)."""
    m = terms.membership(term.kind, x, term.args)
    return m if term.height is None else _height(term) * m


def evaluate(system: ir.System, X) -> np.ndarray:
    """Evaluate `system` on the rows of X: (N, n_inputs) -> (N, n_outputs)."""
    return Reference(system).batch(X)
