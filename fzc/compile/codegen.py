"""Code generation: a Lowered system to the deterministic source of one numba module.

The kernel works on chunks of CH samples in structure-of-arrays form, in a
workspace W of rows of CH values (docs/performance-notes.md: a polynomial exp
that vectorises, and SoA, are what make a fuzzy kernel fast):

  loop A   inputs (clipped where asked) and derived inputs, one row each;
  loop A2  memberships that need a loop of their own (discrete);
  loop B   the argument of every exp the chunk needs: one per exponential
           membership, or one per rule part that is a product (min, max) of
           Gaussian-like memberships, fused: exp(-(q1 + q2 + ...));
  loop C   one vectorised polynomial exp over all those rows (the only copy
           of the exp in the kernel, which keeps compile time down);
  loop D   everything else, straight-line per sample: memberships, hedges,
           named conditions, rule strengths, TSK sums and classification;
  then     Mamdani outputs, one sample at a time over the output grid, in a
           function of its own (a formula term that reads more than x, the
           row's inputs or outputs: its grid computed there for each row, the
           other terms' once in prep; where a TSK output's formula reads a
           Mamdani output declared before it, that function takes one row and
           loop D calls it: every output in declared order).

Parameters are read from the `theta` array (and `aux`, the per-theta values
that `prep` derives: reciprocal widths, sorted discrete points, Mamdani grids),
never written into the source: changing a value never recompiles. Source
lines carry `# fz:LINE` marks back to the rule file.
"""

from __future__ import annotations

import math
import re
from typing import Dict, List, Optional, Sequence, Tuple

from . import lower as L
from . import templates as T
from .rowpath import row_entry
from .scaffold import (DRIVERS, EXP_LOOP, HEADER, float_text, prelude_import, prelude_text,
                       table_loop, zero_loop)
from .templates import Body

CH = 256  # samples per chunk: a row is 2 KiB in float64, a chunk's rows stay in L1/L2
_DEFUZZ_MODE = {"mean_of_maximum": 0, "smallest_of_maximum": 1, "largest_of_maximum": 2}


class Generator:
    """Builds the module text for one lowered system and one float type."""

    def __init__(self, low: L.Lowered, dtype: str = "float64"):
        if dtype not in ("float64", "float32"):
            raise ValueError(f"dtype is float64 or float32, not {dtype!r}")
        self.low = low
        self.f32 = dtype == "float32"
        self.dtype = dtype
        self.consts: Dict[float, str] = {}
        self.counter = [0]
        self.n_rows = len(low.vars)
        self.exp_rows: List[int] = []
        self.zero_rows: List[int] = []  # exp rows that q tables accumulate into
        self.q_square: List[Tuple[int, int, int, int]] = []  # (x row, centre, scales, exp row)
        self.q_abs: List[Tuple[int, int, int, int]] = []
        self.n_aux = 0
        self.hoisted: Dict[str, str] = {}  # theta/aux index text -> local name in serial_nb
        self.pre = self.body("    ")  # serial_nb's preamble (hoisted parameters)
        self.prep = self.body("    ")
        self.A = self.body("        ")
        self.A2 = self.body("        ")
        self.B = self.body("        ")
        self.D = self.body("        ")
        self.out_rows: List[Tuple[int, str]] = []  # (output index, row offset or constant)
        self.mamdani: List[str] = []  # function texts
        # Mamdani outputs computed in loop D, row by row in declared order (a TSK
        # output's formula reads one declared before it): called from there
        self.row_mamdani: List[int] = []
        self.memo: Dict[tuple, str] = {}
        self.out_local: Dict[int, str] = {}  # TSK output -> its value's local in loop D
        self.hold: List[Tuple[int, int]] = []  # (output index, aux slot of its previous value)
        # (output index, aux slot) of outputs formulas read as of the evaluation before
        self.prev: List[Tuple[int, int]] = []
        self.mark = ""  # the `# fz:LINE` of what loop D is generating, for loop B
        # (output, term) a condition reads -> [its degree so far, where concluded]
        self.degrees: Dict[Tuple[int, str], List[str]] = {}
        self.b_mark = ""

    # ------------------------------------------------------------ helpers
    def c(self, v: float) -> str:
        if not self.f32:
            return float_text(v)
        key = float(v) if not math.isnan(v) else "nan"
        if key not in self.consts:
            self.consts[key] = f"_k{len(self.consts)}"
        return self.consts[key]

    def body(self, indent: str) -> Body:
        return Body(self.c, indent, self.counter)

    def row(self) -> int:
        self.n_rows += 1
        return (self.n_rows - 1) * CH

    def aux(self, n: int) -> int:
        self.n_aux += n
        return self.n_aux - n

    def p(self, k: int) -> str:
        """theta[k], hoisted into a local of serial_nb."""
        return self._hoist(f"theta[{k}]", f"p{k}")

    def a(self, k: int) -> str:
        return self._hoist(f"aux[{k}]", f"a{k}")

    def _hoist(self, src: str, name: str) -> str:
        if src not in self.hoisted:
            self.hoisted[src] = name
            self.pre.emit(f"{name} = {src}")
        return self.hoisted[src]

    def var(self, b: Body, loop: str, v: int) -> str:
        key = (loop, "x", v)
        if key not in self.memo:
            self.memo[key] = b.tmp(f"W[{v * CH} + i]", f"{loop}x{v}_")
        return self.memo[key]

    # ------------------------------------------------------------ loop A: variables
    def variables(self) -> None:
        low, b = self.low, self.A
        names: Dict[int, str] = {}
        for v, var in enumerate(low.vars):
            if var.expr is None:
                x = b.tmp(f"X[lo + i, {v}]", "in")
            else:
                b.emit(f"# fz:{var.line} let {var.name}")
                x = b.name(self.arith(var.expr, names))
            if var.clip is not None:
                lo, hi = (self.c(z) for z in var.clip)
                x = b.tmp(f"({lo} if {x} < {lo} else ({hi} if {x} > {hi} else {x}))", "in")
            names[v] = x
            b.emit(f"W[{v * CH} + i] = {x}")

    def fexpr(self, b, e, env) -> str:
        """A formula term's arithmetic in body b: env["x"] the term's own variable,
        ("out", k) the value of output k (computed before), ("var", i) variable i."""
        tag = e[0]
        if tag == "num":
            return self.c(e[1])
        if tag == "x":
            return env["x"]
        if tag == "var":
            return env.get(e, None) or self.var(b, "d", e[1])
        if tag in ("out", "prev") and e in env:  # bound by the caller (a Mamdani row)
            return env[e]
        if tag == "out":
            return self.out_local[e[1]]
        if tag == "prev":  # the output's value of the evaluation before
            return self.a(self.prev_slot(e[1]))
        if tag == "neg":
            return f"-{b.name(self.fexpr(b, e[1], env))}"
        if tag == "bin":
            x = b.name(self.fexpr(b, e[2], env))
            y = b.name(self.fexpr(b, e[3], env))
            return f"{x} {e[1]} {y}"
        return T.call(e[1], b, [b.name(self.fexpr(b, a, env)) for a in e[2]])

    def arith(self, e, names) -> str:
        b, tag = self.A, e[0]
        if tag == "num":
            return self.c(e[1])
        if tag == "var":
            return names[e[1]]
        if tag == "neg":
            return f"-{b.name(self.arith(e[1], names))}"
        if tag == "bin":
            x = b.name(self.arith(e[2], names))
            y = b.name(self.arith(e[3], names))
            return f"{x} {e[1]} {y}"
        args = [b.name(self.arith(a, names)) for a in e[2]]
        return T.call(e[1], b, args)

    # ------------------------------------------------------------ loops B, C: the exps
    def scale_base(self, mf: L.MF) -> int:
        """Where in aux a quadratic term's scales are (computed in prep)."""
        key = ("scales", mf)
        if key not in self.memo:
            base = self.aux(T.scale_count(mf.kind))
            P = [f"theta[{k}]" for k in mf.params]
            big = self.c(1e30 if self.f32 else 1e200)
            self.prep.emit(f"# fz:{mf.line} {mf.kind} scales")
            for j, text in enumerate(T.prep_scales(mf.kind, self.prep, P, big)):
                self.prep.emit(f"aux[{base + j}] = {text}")
            self.memo[key] = str(base)
        return int(self.memo[key])

    def scales(self, mf: L.MF) -> List[str]:
        base = self.scale_base(mf)
        return [self.a(base + j) for j in range(T.scale_count(mf.kind))]

    def q(self, atom: L.Atom) -> str:
        """q of a quadratic atom, computed in loop B."""
        key = ("q", atom.var, atom.mf)
        if key not in self.memo:
            x = self.var(self.B, "b", atom.var)
            P = [self.p(k) for k in atom.mf.params]
            self.memo[key] = self.B.name(T.quadratic(atom.mf.kind, self.B, x, P, self.scales(atom.mf)))
        return self.memo[key]

    def mark_b(self) -> None:
        if self.mark and self.mark != self.b_mark:
            self.B.emit(self.mark)
            self.b_mark = self.mark

    def exp_slot(self, key: tuple, make_arg) -> str:
        """The exp of an argument computed in loop B, as a loop-D temporary."""
        if key not in self.memo:
            self.mark_b()
            off = self.row()
            self.exp_rows.append(off)
            self.B.emit(f"W[{off} + i] = {make_arg()}")
            self.memo[key] = self.D.tmp(f"W[{off} + i]", "e")
        return self.memo[key]

    def sum_slot(self, atoms: Sequence[L.Atom]) -> str:
        """exp(-(q1 + q2 + ...)) of quadratic atoms. The Gaussians and spikes go
        into constant tables that one generic loop per kind works through (a row
        of each: W[e] -= q), which keeps the source short and compiles fast
        however many rules there are; other kinds add their q in loop B."""
        key = ("sum", tuple((a.var, a.mf) for a in atoms))
        if key not in self.memo:
            off = self.row()
            self.exp_rows.append(off)
            self.zero_rows.append(off)
            for a in atoms:
                table = {"gauss": self.q_square, "gaussian": self.q_square,
                         "spike": self.q_abs}.get(a.mf.kind)
                if table is not None:
                    table.append((a.var * CH, a.mf.params[0], self.scale_base(a.mf), off))
                else:
                    q = self.q(a)
                    self.mark_b()
                    self.B.emit(f"W[{off} + i] = W[{off} + i] - {q}")
            self.memo[key] = self.D.tmp(f"W[{off} + i]", "e")
        return self.memo[key]

    # ------------------------------------------------------------ loop D: conditions
    def membership(self, atom: L.Atom) -> str:
        key = ("m", atom.var, atom.mf)
        if key in self.memo:
            return self.memo[key]
        mf, D = atom.mf, self.D
        if mf.kind in T.QUADRATIC:
            m = self.sum_slot([atom])
        elif mf.kind in T.EXP_KINDS:
            x = self.var(self.B, "b", atom.var)
            P = [self.p(k) for k in mf.params]
            args = None

            def arg(j):
                def make():
                    nonlocal args
                    if args is None:
                        args = T.exp_arguments(mf.kind, self.B, x, P, [])
                    return args[j]
                return make
            n = 2 if mf.kind in ("sigmoid_difference", "sigmoid_product") else 1
            E = [self.exp_slot(("exp", atom.var, mf, j), arg(j)) for j in range(n)]
            m = D.name(T.from_exp(mf.kind, D, E), "m")
        elif mf.kind in T.ROW_KINDS:
            m = D.tmp(f"W[{self.discrete_row(atom)} + i]", "m")
        elif mf.kind == "formula":
            x = self.var(D, "d", atom.var)
            v = D.name(self.fexpr(D, mf.formula, {"x": x}))
            m = D.tmp(f"({v} if {x} == {x} else {x})", "m")
        else:
            x = self.var(D, "d", atom.var)
            m = D.name(T.plain_membership(mf.kind, D, x, [self.p(k) for k in mf.params]), "m")
        if mf.height is not None:
            m = D.tmp(f"{self.c(mf.height)} * {m}", "m")
        self.memo[key] = m
        return m

    def discrete_points(self, mf: L.MF) -> int:
        """Where in aux a discrete term's points are, sorted by x (computed in prep)."""
        key = ("points", mf)
        if key not in self.memo:
            n = len(mf.params) // 2
            base = self.aux(2 * n)
            self.prep.emit(f"# fz:{mf.line} discrete points")
            for j in range(n):
                self.prep.emit(f"aux[{base + j}] = theta[{mf.params[2 * j]}]")
                self.prep.emit(f"aux[{base + n + j}] = theta[{mf.params[2 * j + 1]}]")
            self.prep.emit(f"sort_points(aux, {base}, {n})")
            self.memo[key] = str(base)
        return int(self.memo[key])

    def discrete_row(self, atom: L.Atom) -> int:
        key = ("discrete", atom.var, atom.mf)
        if key not in self.memo:
            n = len(atom.mf.params) // 2
            base = self.discrete_points(atom.mf)
            off = self.row()
            x = self.var(self.A2, "a", atom.var)
            self.A2.emit(f"W[{off} + i] = interp({x}, aux, {base}, {n})")
            self.memo[key] = str(off)
        return int(self.memo[key])

    def atom(self, atom: L.Atom) -> str:
        m = self.membership(atom)
        if not atom.hedges:
            return m
        key = ("h", atom.var, atom.mf, atom.hedges)
        if key not in self.memo:
            self.memo[key] = T.hedges(atom.hedges, self.D, m)
        return self.memo[key]

    def fusable(self, x) -> bool:
        return (isinstance(x, L.Atom) and not x.hedges and x.mf.kind in T.QUADRATIC
                and x.mf.height is None)

    def cond(self, node) -> str:
        D, low = self.D, self.low
        if isinstance(node, L.Atom):
            return self.atom(node)
        if isinstance(node, L.Zero):  # a disabled input's condition
            return self.c(0.0)
        if isinstance(node, L.Degree):  # an output's degree so far (not memoised: it grows)
            got = self.degrees.get((node.out, node.term))
            v = got[0] if got is not None else self.c(0.0)
            return T.hedges(node.hedges, D, v) if node.hedges else v
        if isinstance(node, L.Not):
            return D.name(f"{self.c(1.0)} - {D.name(self.cond(node.operand))}")
        if isinstance(node, L.Named):
            key = ("named", node.name)
            if key not in self.memo:
                line = next(ln for n, _, ln in low.conditions if n == node.name)
                outer, self.mark = self.mark, f"# fz:{line} let {node.name}"
                D.emit(self.mark)
                self.memo[key] = D.name(self.cond(low.condition(node.name)), "c")
                self.mark = outer
            return self.memo[key]
        kind, norm = ("and", low.and_) if isinstance(node, L.And) else ("or", low.or_)
        norm = node.norm or norm  # a block's own
        ops = list(node.operands)
        fused = [x for x in ops if self.fusable(x)]
        how = {("and", "product"): "sum", ("and", "min"): "max", ("or", "max"): "min"}.get(
            (kind, norm))
        values = []
        if how and len(fused) >= 2:
            values.append(self.fused(how, fused))
            ops = [x for x in ops if not self.fusable(x)]
        values += [self.cond(x) for x in ops]
        return T.fold(kind, norm, D, values)

    def fused(self, how: str, atoms: Sequence[L.Atom]) -> str:
        """exp(-(q1 + q2 + ...)) for a product, exp(-max q) for a min, exp(-min q) for a max."""
        if how == "sum":
            return self.sum_slot(atoms)

        def make():
            qs = [self.q(a) for a in atoms]
            f = T.np_max if how == "max" else T.np_min
            acc = qs[0]
            for q in qs[1:]:
                acc = self.B.name(f(self.B, acc, q))
            return f"-{acc}"
        key = ("fused", how, tuple((a.var, a.mf) for a in atoms))
        return self.exp_slot(key, make)

    # ------------------------------------------------------------ loop D: rules and outputs
    def rules(self) -> None:
        low, D, c = self.low, self.D, self.c
        acc: Dict[int, List[str]] = {}  # tsk output -> [num, den]
        strengths: Dict[int, Dict[int, str]] = {}  # class output -> class -> strength
        rows: Dict[tuple, int] = {}  # (rule index, strength hedges) -> strength row (Mamdani)
        for k, o in enumerate(low.outputs):
            if o.kind in ("tsk", "tsukamoto"):
                acc[k] = [D.tmp(c(0.0), "num"), D.tmp(c(0.0), "den")]
            elif o.kind == "class":
                strengths[k] = {}
        # TSK outputs whose formula terms read other outputs: their sums are made
        # after those outputs (all of them then, in rule order)
        later = {k for r in low.rules for k, cons in r.consequents
                 if isinstance(cons, L.TermValue) and cons.formula is not None
                 and _reads_outputs(cons.formula)}
        deferred: Dict[int, List[Tuple[str, object]]] = {k: [] for k in later}
        # TSK and Tsukamoto outputs with an `aggregation:`: shares by term, made at the output
        groups: Dict[int, list] = {k: [] for k, o in enumerate(low.outputs)
                                   if o.kind in ("tsk", "tsukamoto") and o.aggregation}
        def consume(r_i, r, s, on=None):
            """Rule r_i's consequents, of strength s (`on`: whether its block's
            activation activates it; None: every rule is)."""
            for k, cons in r.consequents:
                o = low.outputs[k]
                if k in groups:
                    self.join(groups[k], o.aggregation, s, cons, on)
                elif k in later:
                    deferred[k].append((s, cons, on))
                elif o.kind == "tsk":
                    acc[k] = self.tsk_sum(acc[k], s, cons, on)
                elif o.kind == "tsukamoto":
                    w = T.hedges(cons.hedges, D, s) if cons.hedges else s
                    acc[k] = self.tsukamoto_sum(acc[k], w, cons, on)
                elif o.kind == "class":
                    old = strengths[k].get(cons.index)
                    strengths[k][cons.index] = s if old is None else D.name(
                        T.norm("or", low.aggregation, D, old, s))
                elif (r_i, cons.strength) not in rows:  # its (hedged) strength's row
                    key = (r_i, cons.strength)
                    rows[key] = self.row()
                    w = T.hedges(cons.strength, D, s) if cons.strength else s
                    D.emit(f"W[{rows[key]} + i] = {w}")

        # a TSK output's formula reads a Mamdani output declared before it: the
        # Mamdani outputs are computed in loop D, all outputs in declared order
        in_order = any(low.outputs[j].kind == "mamdani" for r in low.rules
                       for _, cons in r.consequents if isinstance(cons, L.TermValue)
                       and cons.formula is not None for j in _outputs_read(cons.formula))
        reads = _degree_keys(low)
        if reads:  # conditions read outputs' degrees: each rule after those before
            self.ordered_rules(consume, reads)
        pending: List[Tuple[int, object, str]] = []  # rules of a block with an activation
        for r_i, r in enumerate(low.rules if not reads else ()):
            self.mark = f"# fz:{r.line} rule {r.label}"
            D.emit(self.mark)
            s = D.name(self.cond(r.cond))
            if r.weight is not None:
                s = D.tmp(f"{s} * {self.p(r.weight)}", "s")
            if r.activation is None:
                consume(r_i, r, s)
                continue
            pending.append((r_i, r, s))
            nxt = low.rules[r_i + 1] if r_i + 1 < len(low.rules) else None
            if nxt is None or nxt.block != r.block:
                D.emit(f"# fz:{r.line} activation {' '.join(map(str, r.activation))} "
                       f"of block {r.block}")
                for (q_i, q, _), (a, on) in zip(pending, self.activate(
                        r.activation, [x for _, _, x in pending])):
                    consume(q_i, q, a, on)
                pending = []
        for k, o in enumerate(low.outputs):
            D.emit(f"# fz:{o.line} output {o.name}")
            for s, cons, on in deferred.get(k, ()):
                acc[k] = self.tsk_sum(acc[k], s, cons, on)
            for _, w, st, cons in groups.get(k, ()):
                on = None if st == "True" else st
                acc[k] = (self.tsk_sum(acc[k], w, cons, on, hedged=False) if o.kind == "tsk"
                          else self.tsukamoto_sum(acc[k], w, cons, on))
            if o.kind in ("tsk", "tsukamoto"):
                self.tsk_output(k, o, *acc[k])
            elif o.kind == "class":
                self.class_output(k, o, strengths[k])
            elif in_order:
                self.mamdani_in_d(k, o, rows)
            else:
                self.mamdani_output(k, o, rows)

    def strength(self, r) -> str:
        """Rule r's degree (its condition times its weight), marked."""
        D = self.D
        self.mark = f"# fz:{r.line} rule {r.label}"
        D.emit(self.mark)
        s = D.name(self.cond(r.cond))
        if r.weight is not None:
            s = D.tmp(f"{s} * {self.p(r.weight)}", "s")
        return s

    def ordered_rules(self, consume, reads) -> None:
        """The rules of a system whose conditions read outputs' degrees (the
        reference's `_in_order`): a block's rules concluded one by one (general,
        first, threshold in rule order, last backwards; an activated rule's
        degree is known before the next is read), or (highest, lowest,
        proportional) all read before any is concluded; then consumed in rule order."""
        low, D, c = self.low, self.D, self.c
        k = 0
        while k < len(low.rules):
            j = k
            while j < len(low.rules) and low.rules[j].block == low.rules[k].block:
                j += 1
            act = low.rules[k].activation
            got: Dict[int, Tuple[str, Optional[str]]] = {}
            if act is None:
                for q in range(k, j):
                    got[q] = (self.strength(low.rules[q]), None)
                    self.conclude(low.rules[q], got[q][0], None, reads)
            elif act[0] in ("first", "last", "threshold"):
                name, n, cmp, thr = act
                count = D.tmp(c(0.0), "cnt")
                for q in (range(k, j) if name != "last" else reversed(range(k, j))):
                    s = self.strength(low.rules[q])
                    if name == "threshold":
                        on = D.tmp(f"{s} {self._CMP[cmp]} {c(thr)}", "on")
                    else:
                        on = D.tmp(f"({count} < {c(float(n))}) and ({s} > {c(0.0)}) "
                                   f"and ({s} >= {c(thr)})", "on")
                        count = D.tmp(f"{count} + ({c(1.0)} if {on} else {c(0.0)})", "cnt")
                    got[q] = (D.tmp(f"({s} if {on} else {c(0.0)})", "act"), on)
                    self.conclude(low.rules[q], got[q][0], on, reads)
            else:
                ss = [self.strength(low.rules[q]) for q in range(k, j)]
                r = low.rules[j - 1]
                D.emit(f"# fz:{r.line} activation {' '.join(map(str, act))} of block {r.block}")
                for q, a_on in zip(range(k, j), self.activate(act, ss)):
                    got[q] = a_on
                    self.conclude(low.rules[q], a_on[0], a_on[1], reads)
            for q in range(k, j):
                consume(q, low.rules[q], *got[q])
            k = j

    def conclude(self, r, s: str, on: Optional[str], reads) -> None:
        """Rule r concludes its terms with degree s where `on` (None: always): each
        term a condition reads joins its degree so far with the output's
        aggregation (unbounded_sum for a TSK or Tsukamoto output without one),
        from the first conclusion's (the reference's `_conclude`)."""
        D, c = self.D, self.c
        for k, cons in r.consequents:
            key = (k, getattr(cons, "term", None))
            if key not in reads or getattr(cons, "sign", 1.0) < 0:
                continue
            h = cons.strength if isinstance(cons, L.Fuzzy) else cons.hedges
            w = T.hedges(h, D, s) if h else s
            agg = self.low.outputs[k].aggregation or "unbounded_sum"
            g = self.degrees.get(key)
            if g is None:
                v = w if on is None else D.tmp(f"({w} if {on} else {c(0.0)})", "dg")
                self.degrees[key] = [v, "True" if on is None else on]
                continue
            g[0], g[1] = self._fold(g[0], g[1], w, agg, on, "dg")

    def join(self, groups: list, agg: str, s: str, cons, on: Optional[str]) -> None:
        """One more conclusion of an output with an `aggregation:` (the
        reference's `_shares`): one of a term (negated ones apart) joins that
        term's share, [key, strength, started, consequent]: its strength the
        aggregation of theirs (hedged; where activated), started where any is."""
        D, c = self.D, self.c
        w = T.hedges(cons.hedges, D, s) if getattr(cons, "hedges", ()) else s
        term = getattr(cons, "term", None)
        key = None if term is None else (term, cons.sign)
        g = next((x for x in groups if key is not None and x[0] == key), None)
        if g is None:
            w0 = w if on is None else D.tmp(f"({w} if {on} else {c(0.0)})", "w")
            groups.append([key, w0, "True" if on is None else on, cons])
            return
        g[1], g[2] = self._fold(g[1], g[2], w, agg, on, "w")

    def _fold(self, old: str, started: str, w: str, agg: str, on: Optional[str],
              tag: str):
        """(value, started) after joining strength w (where `on`, when given) into
        a running `agg` of `old`, which counts only where `started`."""
        D = self.D
        both = D.name(T.norm("or", agg, D, old, w))
        new = both if started == "True" else D.tmp(f"({both} if {started} else {w})", tag)
        if on is None:
            return new, "True"
        new = D.tmp(f"({new} if {on} else {old})", tag)
        return new, started if started == "True" else D.tmp(f"({started} or {on})", "on")

    def tsukamoto_sum(self, acc: List[str], w: str, cons, on: Optional[str]) -> List[str]:
        """[num, den] after one Tsukamoto share of strength w (hedged): its
        term's point at w; a share of strength 0 (or not activated) takes no part."""
        D, c = self.D, self.c
        if on is not None:
            w = D.tmp(f"({w} if {on} else {c(0.0)})", "w")
        wk = w if cons.mf.height is None else D.tmp(f"{w} / {c(cons.mf.height)}")
        z = D.name(T.tsukamoto(cons.mf.kind, D, wk, [self.p(p) for p in cons.mf.params]))
        num, den = acc
        return [D.tmp(f"({num} if {w} == {c(0.0)} else {num} + {w} * {z})", "num"),
                D.tmp(f"{den} + {w}", "den")]

    def tsk_sum(self, acc: List[str], s: str, cons, on: Optional[str] = None,
                hedged: bool = True) -> List[str]:
        """[num, den] after one TSK consequent of strength s (its hedges weigh s
        unless `hedged` is False: s is hedged already); a rule its block's
        activation leaves out (`on` false) takes no part."""
        D = self.D
        w = T.hedges(cons.hedges, D, s) if hedged and getattr(cons, "hedges", ()) else s
        z = D.name(self.tsk_value(cons, w))
        num, den = acc
        if on is not None:
            return [D.tmp(f"(_fma({w}, {z}, {num}) if {on} else {num})", "num"),
                    D.tmp(f"({den} + {w} if {on} else {den})", "den")]
        return [D.tmp(f"_fma({w}, {z}, {num})", "num"), D.tmp(f"{den} + {w}", "den")]

    _CMP = {"lt": "<", "le": "<=", "eq": "==", "ne": "!=", "ge": ">=", "gt": ">"}

    def activate(self, act, ss: List[str]) -> List[Tuple[str, str]]:
        """(degree, on) of each rule of a block with an `activation:` (the
        reference's `activate`, fuzzylite's): `on` whether it is activated, the
        degree 0 where not (proportional: divided by the sum of the activated)."""
        D, c = self.D, self.c
        name, n, cmp, thr = act
        m = len(ss)
        ons: List[str] = [""] * m
        if name in ("first", "last"):
            count = D.tmp(c(0.0), "cnt")
            for j in (range(m) if name == "first" else reversed(range(m))):
                s = ss[j]
                ons[j] = D.tmp(f"({count} < {c(float(n))}) and ({s} > {c(0.0)}) "
                               f"and ({s} >= {c(thr)})", "on")
                count = D.tmp(f"{count} + ({c(1.0)} if {ons[j]} else {c(0.0)})", "cnt")
        elif name in ("highest", "lowest"):
            pos = [D.tmp(f"{s} > {c(0.0)}", "pos") for s in ss]
            op = ">" if name == "highest" else "<"
            for j in range(m):
                rank = c(0.0)
                for i in range(m):
                    if i == j:
                        continue
                    before = f"{ss[i]} {op} {ss[j]}" + (f" or {ss[i]} == {ss[j]}" if i < j else "")
                    rank = D.tmp(f"{rank} + ({c(1.0)} if {pos[i]} and ({before}) else {c(0.0)})",
                                 "rank")
                ons[j] = D.tmp(f"{pos[j]} and {rank} < {c(float(n))}", "on")
        elif name == "proportional":
            total = c(0.0)
            for j, s in enumerate(ss):
                ons[j] = D.tmp(f"{s} > {c(0.0)}", "on")
                total = D.tmp(f"{total} + ({s} if {ons[j]} else {c(0.0)})", "tot")
            return [(D.tmp(f"({s} / {total} if {on} else {c(0.0)})", "act"), on)
                    for s, on in zip(ss, ons)]
        else:
            ons = [D.tmp(f"{s} {self._CMP[cmp]} {c(thr)}", "on") for s in ss]
        return [(D.tmp(f"({s} if {on} else {c(0.0)})", "act"), on) for s, on in zip(ss, ons)]

    def tsk_value(self, cons, w: Optional[str] = None) -> str:
        """A TSK consequent's value; of a membership term, its membership of the
        (hedged) strength w (fuzzylite's TakagiSugeno z = T(w))."""
        D = self.D
        if isinstance(cons, L.Linear):
            parts = []
            for p, v in cons.terms:
                parts.append(self.p(p) if v is None else f"{self.p(p)} * {self.var(D, 'd', v)}")
            z = D.name(parts[0])
            for part in parts[1:]:
                z = D.tmp(f"{z} + {part}", "z")
        elif cons.kind == "formula":  # x: the strength
            z = D.name(self.fexpr(D, cons.formula, {} if w is None else {"x": w}))
        elif cons.mf is not None:
            z = self.strength_membership(cons.mf, w)
        elif cons.kind == "constant":
            z = self.p(cons.params[0])
        else:
            P = cons.params
            if len(P) == 1:
                z = self.p(P[0])
            else:
                acc = D.name(f"{self.p(P[1])} * {self.var(D, 'd', 0)}")
                for j in range(2, len(P)):
                    acc = D.tmp(f"{acc} + {self.p(P[j])} * {self.var(D, 'd', j - 1)}", "z")
                z = D.tmp(f"{self.p(P[0])} + {acc}", "z")
        return z if cons.sign > 0 else D.tmp(f"-{z}", "z")

    def strength_membership(self, mf: L.MF, w: str) -> str:
        """A TSK output term's membership of a rule's strength w, times its height."""
        D = self.D
        if mf.kind in T.ROW_KINDS:
            m = D.tmp(f"interp({w}, aux, {self.discrete_points(mf)}, {len(mf.params) // 2})", "z")
        else:
            m = D.name(T.exact_membership(mf.kind, D, w, [self.p(k) for k in mf.params]), "z")
        return m if mf.height is None else D.tmp(f"{self.c(mf.height)} * {m}", "z")

    def finish(self, b: Body, o: L.Output, v: str) -> str:
        if o.clip and o.range is not None:
            lo, hi = (self.c(z) for z in o.range)
            v = b.tmp(f"({lo} if {v} < {lo} else ({hi} if {v} > {hi} else {v}))", "y")
        return v

    def prev_slot(self, k: int) -> int:
        """The aux slot of output k's value of the evaluation before, for formulas
        that read it: prep fills it with NaN (fuzzylite's value before the first);
        the Kernel's post-pass (hold_nb, every row) sets it."""
        for kk, slot in self.prev:
            if kk == k:
                return slot
        slot = self.aux(1)
        o = self.low.outputs[k]
        self.prep.emit(f"# fz:{o.line} {o.name}: its value of the evaluation before (none)")
        self.prep.emit(f"aux[{slot}] = {self.c(math.nan)}")
        self.prev.append((k, slot))
        return slot

    def hold_slot(self, k: int, o: L.Output) -> int:
        """The aux slot of held output k's previous value: prep fills it with the
        default (each row then as the first); the Kernel's post-pass sets it."""
        for kk, slot in self.hold:
            if kk == k:
                return slot
        slot = self.aux(1)
        self.prep.emit(f"# fz:{o.line} {o.name}: hold, the value before (the default)")
        self.prep.emit(f"aux[{slot}] = {self.c(o.default)}")
        self.hold.append((k, slot))
        return slot

    def tsk_output(self, k: int, o: L.Output, num: str, den: str) -> None:
        D, c = self.D, self.c
        v = D.tmp(f"{num} / {den}" if o.defuzzify in ("weighted_average", "tsukamoto") else num,
                  "y")
        v = self.finish(D, o, v)
        if o.hold:
            prev = self.a(self.hold_slot(k, o))
            v = D.tmp(f"({prev} if ({den} == {c(0.0)} or {v} != {v}) else {v})", "y")
        elif o.nan_default:  # `nan_default: yes`: a NaN value is the default too
            v = D.tmp(f"({c(o.default)} if ({den} == {c(0.0)} or {v} != {v}) else {v})", "y")
        else:
            v = D.tmp(f"({c(o.default)} if {den} == {c(0.0)} else {v})", "y")
        self.out_local[k] = v
        self.store(k, v)

    def class_output(self, k: int, o: L.Output, strengths: Dict[int, str]) -> None:
        D, c = self.D, self.c
        S = [strengths.get(j, c(0.0)) for j in range(len(o.classes))]
        if self.low.classify == "winner":
            best, top = c(0.0), S[0]
            for j in range(1, len(S)):
                best = D.tmp(f"({c(float(j))} if {S[j]} > {top} else {best})", "best")
                top = D.tmp(f"({S[j]} if {S[j]} > {top} else {top})", "top")
            v = best
        else:
            num = " + ".join(f"{s} * {c(float(j))}" for j, s in enumerate(S))
            v = D.tmp(f"({num}) / ({' + '.join(S)})", "y")
        nan = " or ".join(f"{s} != {s}" for s in S)
        zero = " and ".join(f"{s} == {c(0.0)}" for s in S)
        v = D.tmp(f"({c(math.nan)} if ({nan}) else {v})", "y")
        self.store(k, D.tmp(f"({c(o.default)} if ({zero}) else {v})", "y"))

    def store(self, k: int, v: str) -> None:
        off = self.row()
        self.D.emit(f"W[{off} + i] = {v}")
        self.out_rows.append((k, f"W[{off} + i]"))

    # ------------------------------------------------------------ Mamdani
    def grid_mu(self, k: int, o: L.Output, fz: L.Fuzzy, R: int, ybase: int) -> int:
        key = ("mu", k, fz.mf, fz.hedges)
        if key not in self.memo:
            base = self.aux(R)
            b = self.body("        ")
            y = b.tmp(f"aux[{ybase} + g]", "y")
            if fz.mf.kind in T.ROW_KINDS:
                pts = self.discrete_points(fz.mf)
                m = f"interp({y}, aux, {pts}, {len(fz.mf.params) // 2})"
            elif fz.mf.kind == "formula":
                m = self.fexpr(b, fz.mf.formula, {"x": y})
            else:
                m = T.exact_membership(fz.mf.kind, b, y, [f"theta[{p}]" for p in fz.mf.params])
            if fz.mf.height is not None:
                m = f"{self.c(fz.mf.height)} * {b.name(m)}"
            m = T.hedges(fz.hedges, b, b.name(m))
            b.emit(f"aux[{base} + g] = {m}")
            self.prep.emit(f"# fz:{fz.mf.line} {o.name} term on the grid")
            self.prep.emit(f"for g in range({R}):")
            self.prep.lines += b.lines
            self.memo[key] = str(base)
        return int(self.memo[key])

    def mamdani_output(self, k: int, o: L.Output, rows: Dict[tuple, int]) -> None:
        low, c = self.low, self.c
        parts = [(rows[(i, cons.strength)], cons, r.implication or low.implication)
                 for i, r in enumerate(low.rules) for kk, cons in r.consequents if kk == k]
        lo, hi = o.range
        if not parts or not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            # nothing concludes it, or an infinite or one-point range (never defuzzified)
            self.out_rows.append((k, f"aux[{self.hold_slot(k, o)}]" if o.hold else c(o.default)))
            return
        R = o.resolution
        lo, hi = o.range
        ybase = self.aux(R)
        self.prep.emit(f"# fz:{o.line} {o.name}: the grid")
        self.prep.emit(f"dx{k} = ({c(hi)} - {c(lo)}) / {c(float(R))}")
        self.prep.emit(f"for g in range({R}):")
        self.prep.emit(f"    aux[{ybase} + g] = {c(lo)} + (g + {c(0.5)}) * dx{k}")
        # a formula that reads more than x (inputs, outputs): its grid row by row
        mus = [None if _reads_row(cons.mf) else self.grid_mu(k, o, cons, R, ybase)
               for _, cons, _ in parts]
        f = self.body("            ")
        ws = [f.tmp(f"W[{row} + i]", "w") for row, _, _ in parts]
        g = self.body("                ")
        env = self.row_env(f, [cons for (_, cons, _), mu in zip(parts, mus) if mu is None])
        vals = [g.name(T.norm("and", imp, g, w, f"aux[{mu} + g]" if mu is not None
                              else self.row_mu(g, cons, env)))
                for w, mu, (_, cons, imp) in zip(ws, mus, parts)]
        # memberships that may leave [0, 1] (formula, discrete degrees, a height > 1):
        # the aggregate starts at 0, as the reference's (elsewhere the same as v0)
        free = any(cons.mf.kind == "formula" or cons.mf.kind in T.ROW_KINDS or
                   (cons.mf.height is not None and cons.mf.height > 1.0) for _, cons, _ in parts)
        if free:
            vals = [g.name(T.norm("or", o.aggregation, g, c(0.0), vals[0]))] + vals[1:]
        g.emit(f"agg[g] = {T.fold('or', o.aggregation, g, vals)}")
        d = o.defuzzify
        call = (f"defuzz_maxima(agg, grid, {R}, {_DEFUZZ_MODE[d]})" if d in _DEFUZZ_MODE
                else f"defuzz_{d}(agg, grid, {R})")
        e = self.body("            ")
        e.emit(f"nan, zero = agg_flags(agg, {R})")
        if d == "bisector":  # the total is the running sum's last (fuzzylite's, the reference's)
            v = self.bisector(e, R)
        else:
            v = e.tmp(call, "y")
        if free and d in ("smallest_of_maximum", "largest_of_maximum"):
            # no positive maximum (an aggregate below 0): NaN, as the reference's
            none = c(math.inf if d == "smallest_of_maximum" else -math.inf)
            v = e.tmp(f"({c(math.nan)} if {v} == {none} else {v})", "y")
        v = e.tmp(f"({c(math.nan)} if nan else {v})", "y")
        v = self.finish(e, o, v)
        if o.hold:
            e.emit(f"out[lo + i, {k}] = (aux[{self.hold_slot(k, o)}] if (zero or {v} != {v}) "
                   f"else {v})")
        elif o.nan_default:  # `nan_default: yes`: a NaN value is the default too
            e.emit(f"out[lo + i, {k}] = ({c(o.default)} if (zero or {v} != {v}) else {v})")
        else:
            e.emit(f"out[lo + i, {k}] = ({c(o.default)} if zero else {v})")
        if k in self.row_mamdani:  # one row i, called from loop D
            lines = [f"# fz:{o.line} output {o.name}", "@_exact",
                     f"def _mamdani_{k}(W, aux, out, lo, i):",
                     f"    agg = np.empty({R}, _DT)", f"    grid = aux[{ybase}:{ybase + R}]"] + [
                     ln[8:] for ln in f.lines] + [f"    for g in range({R}):"] + [
                     ln[8:] for ln in g.lines] + [ln[8:] for ln in e.lines]
            self.mamdani.append("\n".join(lines))
            return
        lines = [f"# fz:{o.line} output {o.name}", "@_exact",
                 f"def _mamdani_{k}(W, aux, out, lo, m):",
                 f"    agg = np.empty({R}, _DT)", f"    grid = aux[{ybase}:{ybase + R}]",
                 "    for i in range(m):"] + [ln[4:] for ln in f.lines] + [
                 f"        for g in range({R}):"] + [ln[4:] for ln in g.lines] + [
                 ln[4:] for ln in e.lines]
        self.mamdani.append("\n".join(lines))

    def row_env(self, f: Body, fuzzies) -> dict:
        """The row's values the formulas of `fuzzies` read, as locals of a Mamdani
        function's row loop f: ("var", v) the variable, ("out", k) output k of this
        row (computed before), ("prev", k) its value of the evaluation before."""
        env: dict = {}

        def walk(e):
            if e[0] in ("var", "out", "prev") and e not in env:
                src = {"var": lambda: f"W[{e[1] * CH} + i]",
                       "out": lambda: f"out[lo + i, {e[1]}]",
                       "prev": lambda: f"aux[{self.prev_slot(e[1])}]"}[e[0]]()
                env[e] = f.tmp(src, "v")
            elif e[0] == "neg":
                walk(e[1])
            elif e[0] == "bin":
                walk(e[2])
                walk(e[3])
            elif e[0] == "call":
                for a in e[2]:
                    walk(a)
        for fz in fuzzies:
            walk(fz.mf.formula)
        return env

    def row_mu(self, g: Body, fz: L.Fuzzy, env: dict) -> str:
        """A Mamdani formula term's membership (hedged) at grid point g of this row."""
        key = ("rowmu", fz.mf, fz.hedges)
        if key not in env:
            if "x" not in env:
                env["x"] = g.tmp("grid[g]", "y")
            m = self.fexpr(g, fz.mf.formula, env)
            env[key] = g.name(T.hedges(fz.hedges, g, g.name(m)))
        return env[key]

    def mamdani_in_d(self, k: int, o: L.Output, rows: Dict[tuple, int]) -> None:
        """Mamdani output k computed in loop D for row i (outputs in declared order):
        its function of one row is called there; the TSK and Tsukamoto outputs its
        formulas read are stored first (the function reads them from out)."""
        D = self.D
        self.row_mamdani.append(k)
        n = len(self.mamdani)
        self.mamdani_output(k, o, rows)
        if len(self.mamdani) == n:  # never defuzzified: its default (or held value)
            self.row_mamdani.remove(k)
            self.out_local[k] = D.tmp(next(v for kk, v in self.out_rows if kk == k), "y")
            return
        stored = set()
        for r in self.low.rules:
            for kk, cons in r.consequents:
                if kk == k and cons.mf.formula is not None:
                    for j in _outputs_read(cons.mf.formula):
                        if j not in stored and self.low.outputs[j].kind != "mamdani":
                            stored.add(j)
                            D.emit(f"out[lo + i, {j}] = {self.out_local[j]}")
        D.emit(f"_mamdani_{k}(W, aux, out, lo, i)")
        self.out_local[k] = D.tmp(f"out[lo + i, {k}]", "y")

    def bisector(self, e: Body, R: int) -> str:
        """The bisector of agg, inline: the grid point whose running area over the
        total (the running sum's last) is nearest 1/2, the mean of those on a tie."""
        n = self.counter[0] = self.counter[0] + 1
        tot, acc, best, s, cnt, d = (f"{x}{n}" for x in ("tot", "acc", "best", "bs", "bc", "bd"))
        e.emit(f"{tot} = 0.0")
        e.emit(f"for g in range({R}):")
        e.emit(f"    {tot} += agg[g]")
        e.emit(f"{acc} = 0.0")
        e.emit(f"{best} = math.inf")
        e.emit(f"{s} = 0.0")
        e.emit(f"{cnt} = 0")
        e.emit(f"for g in range({R}):")
        e.emit(f"    {acc} += agg[g]")
        e.emit(f"    {d} = abs({acc} / {tot} - 0.5)")
        e.emit(f"    if {d} < {best}:")
        e.emit(f"        {best} = {d}")
        e.emit(f"        {s} = grid[g]")
        e.emit(f"        {cnt} = 1")
        e.emit(f"    elif {d} == {best}:")
        e.emit(f"        {s} += grid[g]")
        e.emit(f"        {cnt} += 1")
        return e.tmp(f"{s} / {cnt}", "y")

    # ------------------------------------------------------------ assembly
    def generate(self) -> str:
        self.variables()
        self.rules()
        return self.assemble()

    def assemble(self) -> str:
        low = self.low
        n_w = self.n_rows * CH
        def code(part):  # a body's lines, or none when it holds only comments
            return part.lines if any(not ln.lstrip().startswith("#") for ln in part.lines) else []

        body = []
        for part in (self.A, self.A2):
            if code(part):
                body += ["    for i in range(m):"] + part.lines
        if self.zero_rows:
            body += zero_loop(self.c(0.0))
        for name, table in (("_Q_SQUARE", self.q_square), ("_Q_ABS", self.q_abs)):
            if table:
                body += table_loop(name, "square" if name == "_Q_SQUARE" else "abs")
        if code(self.B):
            body += ["    for i in range(m):"] + self.B.lines
        if self.exp_rows:
            body += EXP_LOOP
        if code(self.D):
            body += ["    for i in range(m):"] + self.D.lines
        if self.out_rows:
            body += ["    for i in range(m):"] + [f"        out[lo + i, {k}] = {src}"
                                                    for k, src in self.out_rows]
        body += [f"    _mamdani_{k}(W, aux, out, lo, m)" for k in self._mamdani_ids()
                 if k not in self.row_mamdani]
        chunk = ["@_exact", "def serial_nb(X, theta, aux, out, W):",
                 '    """out (N, N_OUT) = outputs of the rows of X (N, N_IN) on this thread, in',
                 '    chunks of CH rows; W a workspace of N_W values."""',
                 "    n = X.shape[0]"] + self.pre.lines + [
                 "    for lo in range(0, n, CH):", "        m = min(CH, n - lo)"] + [
                 "    " + line for line in body]
        prep = ["@_exact", "def _prep_into(theta, aux):",
                '    """Fill aux with what the kernel derives from theta."""'] + (
            self.prep.lines or ["    pass"])
        consts = "\n".join(f"{n} = np.float32({float_text(v) if v != 'nan' else 'math.nan'})"
                           for v, n in self.consts.items())
        head = [
            f"_DT = np.{self.dtype}",
            f"_exp = pexp{'32' if self.f32 else '64'}",
            f"N_IN = {low.n_inputs}",
            f"N_OUT = {len(low.outputs)}",
            f"N_PARAMS = {low.n_params}",
            f"N_AUX = {max(self.n_aux, 1)}",
            f"CH = {CH}",
            f"N_W = {n_w}",
            f"INPUTS = {tuple(low.inputs)!r}",
            f"OUTPUTS = {tuple(o.name for o in low.outputs)!r}",
            f"_EXP_ROWS = np.array({self.exp_rows!r}, dtype=np.int64)",
            f"_ZERO_ROWS = np.array({self.zero_rows!r}, dtype=np.int64)",
            f"_Q_SQUARE = np.array({self.q_square!r}, dtype=np.int64).reshape(-1, 4)",
            f"_Q_ABS = np.array({self.q_abs!r}, dtype=np.int64).reshape(-1, 4)",
        ]
        if self.hold or self.prev:  # the state carried from row to row
            state = self.hold + self.prev
            head += [f"HOLD_OUT = np.array({[k for k, _ in state]!r}, dtype=np.int64)",
                     f"HOLD_AUX = np.array({[a for _, a in state]!r}, dtype=np.int64)"]
        parts = ["\n".join(head), consts, "\n".join(prep), *self.mamdani, "\n".join(chunk),
                 row_entry(self, self.pre.lines, body), DRIVERS + (
                     PREV_PASS if self.prev else HOLD_PASS if self.hold else "")]
        return "\n\n\n".join(p for p in parts if p) + "\n"

    def _mamdani_ids(self) -> List[int]:
        return [int(t.split("def _mamdani_", 1)[1].split("(", 1)[0]) for t in self.mamdani]


HOLD_PASS = '''

@_exact
def hold_nb(X, theta, aux, out, W, state):
    """`hold: yes`, in row order after out = the rows of X computed with
    aux[HOLD_AUX] NaN (NaN: the output held): each row where a held output is
    NaN again, with aux[HOLD_AUX] = state, the held outputs' values so far;
    state (len(HOLD_OUT),) is updated row by row."""
    for i in range(X.shape[0]):
        held = False
        for j in range(HOLD_OUT.shape[0]):
            if out[i, HOLD_OUT[j]] != out[i, HOLD_OUT[j]]:
                held = True
        if held:
            for j in range(HOLD_OUT.shape[0]):
                aux[HOLD_AUX[j]] = state[j]
            serial_nb(X[i:i + 1], theta, aux, out[i:i + 1], W)
        for j in range(HOLD_OUT.shape[0]):
            state[j] = out[i, HOLD_OUT[j]]
'''


# a formula reads an output's value of the row before: every row again, in order
PREV_PASS = HOLD_PASS.replace(
    "        held = False\n", "        held = True  # a formula reads the row before's outputs\n")
assert PREV_PASS != HOLD_PASS


def _degree_keys(low: L.Lowered) -> set:
    """(output index, term) of every output degree a rule's condition reads."""
    out: set = set()

    def walk(n):
        if isinstance(n, L.Degree):
            out.add((n.out, n.term))
        elif isinstance(n, L.Not):
            walk(n.operand)
        elif isinstance(n, (L.And, L.Or)):
            for x in n.operands:
                walk(x)
    for r in low.rules:
        walk(r.cond)
    return out


def _outputs_read(e) -> List[int]:
    """The outputs a formula reads as of this evaluation, ("out", k)."""
    if e[0] == "out":
        return [e[1]]
    if e[0] == "neg":
        return _outputs_read(e[1])
    if e[0] == "bin":
        return _outputs_read(e[2]) + _outputs_read(e[3])
    if e[0] == "call":
        return [k for a in e[2] for k in _outputs_read(a)]
    return []


def _reads_row(mf: L.MF) -> bool:
    """A formula membership that reads more than x: a variable or an output."""
    def walk(e):
        if e[0] in ("var", "out", "prev"):
            return True
        if e[0] == "neg":
            return walk(e[1])
        if e[0] == "bin":
            return walk(e[2]) or walk(e[3])
        return e[0] == "call" and any(walk(a) for a in e[2])
    return mf.kind == "formula" and mf.formula is not None and walk(mf.formula)


def _reads_outputs(e) -> bool:
    if e[0] == "out":
        return True
    if e[0] == "neg":
        return _reads_outputs(e[1])
    if e[0] == "bin":
        return _reads_outputs(e[2]) or _reads_outputs(e[3])
    if e[0] == "call":
        return any(_reads_outputs(a) for a in e[2])
    return False


_MARK = re.compile(r"# fz:(\d+)")


def generate(low: L.Lowered, dtype: str = "float64", about: str = "",
             standalone: bool = False, file_lines: Optional[bool] = None) -> str:
    """The module text of the kernels of `low` (deterministic: the same structure
    gives the same text). standalone: carry the helpers' source instead of
    importing them from fzc. file_lines (default: standalone): mark the rule file's
    lines as they are (`# fz:35`), for a person to read; else (the cached kernels,
    whose file name is the text's hash) as lines after the system's header
    (`# fz:+5`), so that the same system further down a file (a provenance header
    written above it, another system edited) is the same text, and reuses the same
    machine code."""
    body = Generator(low, dtype).generate()
    if file_lines is None:
        file_lines = standalone
    if not file_lines:
        body = _MARK.sub(lambda m: f"# fz:+{max(0, int(m[1]) - low.line)}", body)
    head = HEADER.format(
        title=f"fzc kernels for system {low.name} ({dtype}); generated, do not edit.",
        about=about or (f"Rule file line {low.line} (marks `# fz:LINE` below point into it)."
                        if file_lines else "Marks `# fz:+N` below point N lines below the "
                        "system's header line in its rule file."),
        inputs=", ".join(low.inputs) or "none",
        outputs=", ".join(o.name for o in low.outputs) or "none",
        n_params=low.n_params, dtype=dtype)
    helpers = prelude_text() if standalone else prelude_import()
    return head + "\n" + helpers + "\n\n" + body
