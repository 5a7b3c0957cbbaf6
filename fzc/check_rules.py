"""Checks on lets, rules, blocks and mirrors, and the unused-name warnings (see fzc/check.py).

Conditions and arithmetic are walked with an `Env`: the system's Scope plus
the aliases of the enclosing block and, inside a `let`, its position (a let
may use only what comes before it).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Dict, Iterator, List, Optional, Tuple

from . import ir
from .check import Ctx, Scope, check_block_settings, fmt, quote_list
from .errors import did_you_mean

# function -> (least, most) number of arguments (None: no limit)
FUNCTIONS = {
    "abs": (1, 1), "min": (2, None), "max": (2, None), "sqrt": (1, 1), "exp": (1, 1),
    "log": (1, 1), "sin": (1, 1), "cos": (1, 1), "tan": (1, 1), "atan2": (2, 2),
    "pow": (2, 2), "clip": (3, 3),
    "lt": (2, 2), "le": (2, 2), "gt": (2, 2), "ge": (2, 2), "eq": (2, 2), "neq": (2, 2),
    "floor": (1, 1), "ceil": (1, 1), "acos": (1, 1), "asin": (1, 1), "atan": (1, 1),
    "sinh": (1, 1), "cosh": (1, 1), "tanh": (1, 1), "log10": (1, 1),
    "round": (1, 1), "log1p": (1, 1), "acosh": (1, 1), "asinh": (1, 1), "atanh": (1, 1),
    "fmod": (2, 2), "mod": (2, 2),
    "logical_and": (2, 2), "logical_or": (2, 2), "logical_not": (1, 1),
}
LABEL = re.compile(r"[A-Za-z_][A-Za-z0-9_]*|[0-9]+")  # what a rule label may be


@dataclass
class Env:
    """Where an expression is checked: aliases in scope (alias -> input, None if bad), let position."""

    scope: Scope
    aliases: Dict[str, Optional[str]] = field(default_factory=dict)
    let_pos: Optional[int] = None

    def resolve(self, name: str) -> Tuple[bool, Optional[str]]:
        """(is it an alias, the input it stands for)."""
        if name in self.aliases:
            return True, self.aliases[name]
        return False, name


# ---------------------------------------------------------------- lets


def check_lets(ctx: Ctx, scope: Scope) -> None:
    """Named conditions are conditions over earlier conditions; derived inputs arithmetic over
    inputs and earlier derived inputs."""
    nest: Dict[str, int] = {}
    for pos, item in enumerate(scope.system.body):
        if isinstance(item, ir.Rule) and item.condition is not None:
            depth = _nesting(item.condition, nest)
            if depth > MAX_NEST and all(v <= MAX_NEST for v in nest.values()):
                ctx.error(f"this rule's condition nests {depth} conditions deep with the "
                          f"named conditions it reads written out (at most {MAX_NEST})",
                          item.label_span or item.span,
                          hint="read fewer named conditions within each other")
        if not isinstance(item, ir.Let):
            continue
        env = Env(scope, let_pos=pos)
        if item.name in scope.conditions:
            check_condition(ctx, env, item.expr)
            nest[item.name] = depth = _nesting(item.expr, nest)
            if depth == MAX_NEST + 1:  # said once, at the first let past the limit
                ctx.error(f"'{item.name}' nests {depth} conditions deep with the named "
                          f"conditions it reads written out (at most {MAX_NEST}: the "
                          "compiler writes a named condition out where it is read)",
                          item.name_span or item.span,
                          hint="read fewer named conditions within each other")
        else:
            check_arith(ctx, env, item.expr)


MAX_NEST = 200  # conditions within conditions, named ones written out: code generation
# recurses three frames a level and lint four, within Python's 1000 (230 still run)


def _nesting(e, nest: Dict[str, int]) -> int:
    """How deep condition e nests with each named condition it reads (`nest`: theirs)
    written out. Iterative: a condition written 20000 deep is measured, not a crash."""
    best, stack = 0, [(e, 1)]
    while stack:
        node, d = stack.pop()
        node = ir.strip_parens(node)
        if isinstance(node, ir.Var) and node.name in nest:
            best = max(best, d - 1 + nest[node.name])
        elif isinstance(node, (ir.And, ir.Or)):
            stack.extend((x, d + 1) for x in node.operands)
        elif isinstance(node, ir.Not):
            stack.append((node.operand, d + 1))
        else:
            best = max(best, d)
    return best


def _later(ctx: Ctx, env: Env, name: str, what: str, e) -> bool:
    """Inside a let: report a use of the let itself or of a later one; True if reported."""
    pos = env.scope.let_pos.get(name)
    if env.let_pos is None or pos is None or pos < env.let_pos:
        return False
    if pos == env.let_pos:
        ctx.error(f"'{name}' refers to itself", e.span)
    else:
        s = env.scope.syms[name]
        ctx.error(f"'{name}' is defined later (line {s.span.line if s.span else '?'}); "
                  f"{what}", e.span)
    return True


# ---------------------------------------------------------------- conditions


def check_condition(ctx: Ctx, env: Env, e) -> None:
    """A fuzzy condition: `x is T` joined by and/or/not, and named conditions by name."""
    if e is None:
        return
    e = ir.strip_parens(e)
    if isinstance(e, ir.Is):
        check_is(ctx, env, e)
    elif isinstance(e, ir.Not):
        check_condition(ctx, env, e.operand)
    elif isinstance(e, (ir.And, ir.Or)):
        for x in e.operands:
            check_condition(ctx, env, x)
    elif isinstance(e, ir.Var):
        _condition_name(ctx, env, e)
    else:
        ctx.error("expected a condition, found arithmetic", getattr(e, "span", None),
                  hint="a condition is 'x is TERM', joined by and, or, not")


def _condition_name(ctx: Ctx, env: Env, e: ir.Var) -> None:
    scope, name = env.scope, e.name
    s = scope.syms.get(name)
    if name in env.aliases or (s is not None and s.kind in ("input", "derived")):
        what = "alias" if name in env.aliases else ("input" if s.kind == "input" else
                                                     "derived input")
        ctx.error(f"expected a condition, found {what} '{name}'", e.span,
                  hint=f"test it against a term: '{name} is TERM'")
    elif s is not None and s.kind == "condition":
        _later(ctx, env, name, "a named condition may use only earlier conditions", e)
        scope.used_names.add(name)
    elif s is not None:
        ctx.error(f"expected a condition, found {s.kind} '{name}'", e.span)
    else:
        ctx.error(f"undefined condition '{name}'", e.span,
                  hint=did_you_mean(name, scope.conditions)
                  or did_you_mean(name, scope.readable() + list(env.aliases)))


def check_is(ctx: Ctx, env: Env, node: ir.Is) -> None:
    """`x is T`: x an input, derived input, alias or disabled output (0); T one of its terms."""
    scope, var = env.scope, node.var
    alias, target = env.resolve(var)
    if target is None:
        return  # the alias's binding is wrong; reported there
    s = scope.syms.get(target)
    if not alias:
        if s is None:
            ctx.error(f"undefined input '{var}'", node.var_span,
                      hint=did_you_mean(var, scope.readable() + list(env.aliases)))
            return
        if s.kind == "output" and _disabled(s.decl):
            # fuzzylite: a proposition on a disabled variable is 0, hedges and all
            terms = scope.output_terms(target)
            if node.term not in terms:
                ctx.error(f"'{var}' has no term '{node.term}'", node.term_span,
                          hint=did_you_mean(node.term, terms))
            return
        if s.kind == "output":
            _output_degree(ctx, env, node, s)
            return
        if s.kind not in ("input", "derived"):
            ctx.error(f"'{var}' is {s.what}, not an input", node.var_span,
                      hint=_not_input_hint(s.kind, var))
            return
    scope.used_names.add(target)
    terms = scope.terms_of(target)
    if terms is None:
        return  # its domain is undefined; reported there
    if node.term in terms:
        scope.use_term(target, node.term)
        return
    shown = f"'{var}' ({target} here)" if alias else f"'{var}'"
    hint = did_you_mean(node.term, terms) or (None if terms else f"'{target}' has no terms")
    ctx.error(f"{shown} has no term '{node.term}'", node.term_span, hint=hint)


def _output_degree(ctx: Ctx, env: Env, node: ir.Is, s) -> None:
    """`y is T` on an (enabled) numeric output in a rule's condition: the degree the
    rules before it concluded `y is T` with (fuzzylite's; docs/semantics.md, *Rules*)."""
    scope, var = env.scope, node.var
    if s.decl.classes:
        ctx.error(f"'{var}' is a classification output; a condition reads a numeric "
                  f"output's degree", node.var_span,
                  hint="a condition tests inputs, or the terms of a numeric output")
        return
    if env.let_pos is not None:
        ctx.error(f"a named condition cannot read output '{var}'", node.var_span,
                  hint=f"'{var} is {node.term}' is the degree the rules before the one that "
                       f"reads it concluded: write it in that rule's condition")
        return
    terms = scope.output_terms(var)
    if node.term not in terms:
        ctx.error(f"'{var}' has no term '{node.term}'", node.term_span,
                  hint=did_you_mean(node.term, terms) or (None if terms else (
                      f"'{var}' has no terms: a condition on an output reads the degree "
                      f"the rules before it concluded one of its terms with")))


def _disabled(decl) -> bool:
    """A numeric output that says `enabled: no` (conditions on it are 0)."""
    return isinstance(decl, ir.Output) and not decl.classes and any(
        st.key == "enabled" and st.value == "no" for st in decl.settings)


def _not_input_hint(kind: str, name: str) -> Optional[str]:
    return {"condition": f"a named condition is used by its name alone: 'if {name} then ...'",
            "output": "a condition tests inputs; outputs are what rules conclude",
            "domain": "test an input that uses the domain"}.get(kind)


# ---------------------------------------------------------------- arithmetic


def check_arith(ctx: Ctx, env: Env, e) -> None:
    """A derived input's expression: numbers, inputs, earlier derived inputs, known functions."""
    if e is None:
        return
    e = ir.strip_parens(e)
    if isinstance(e, ir.Var):
        _arith_name(ctx, env, e)
    elif isinstance(e, ir.BinOp):
        check_arith(ctx, env, e.left)
        check_arith(ctx, env, e.right)
    elif isinstance(e, ir.Neg):
        check_arith(ctx, env, e.operand)
    elif isinstance(e, ir.Call):
        _check_call(ctx, env, e)
    elif isinstance(e, (ir.Is, ir.Not, ir.And, ir.Or)):
        ctx.error("a condition cannot be used in arithmetic", e.span)


def _arith_name(ctx: Ctx, env: Env, e: ir.Var) -> None:
    scope, name = env.scope, e.name
    s = scope.syms.get(name)
    rule = "a derived input may use only inputs and earlier derived inputs"
    if s is None:
        earlier = [n for n in scope.readable()
                   if env.let_pos is None or scope.syms[n].pos < env.let_pos]
        ctx.error(f"undefined input '{name}'", e.span, hint=did_you_mean(name, earlier))
    elif s.kind == "input":
        scope.used_names.add(name)
    elif s.kind == "derived":
        _later(ctx, env, name, rule, e)
        scope.used_names.add(name)
    elif s.kind == "condition":
        ctx.error(f"'{name}' is a condition; it cannot be used in arithmetic", e.span)
    else:
        ctx.error(f"'{name}' is {s.what}; {rule}", e.span)


def _check_call(ctx: Ctx, env: Env, e: ir.Call) -> None:
    name_sp = ctx.head(e.span, len(e.func))
    spec = FUNCTIONS.get(e.func)
    n = len(e.args)
    if spec is None:
        ctx.error(f"unknown function '{e.func}'", name_sp,
                  hint=did_you_mean(e.func, FUNCTIONS) or f"the functions are {', '.join(FUNCTIONS)}")
    else:
        lo, hi = spec
        if n < lo or (hi is not None and n > hi):
            want = (f"{lo} or more arguments" if hi is None else
                    f"{lo} argument{'s' if lo != 1 else ''}")
            ctx.error(f"'{e.func}' takes {want}, not {n}", name_sp)
    for a in e.args:
        check_arith(ctx, env, a)


# ---------------------------------------------------------------- rules and blocks


class Labels:
    """Rule labels of one system: explicit ones, and the position of unlabelled rules.

    Mirror rules (`MIRROR.LABEL`) need no entry: a written label has no dot, so they can
    clash only when two blocks share a name, which is reported as such.
    """

    def __init__(self, ctx: Ctx):
        self.ctx = ctx
        self.seen: Dict[str, Tuple[ir.Rule, bool]] = {}

    def add(self, rule: ir.Rule, position: int) -> None:
        ctx = self.ctx
        explicit = rule.label is not None
        label = rule.label if explicit else str(position)
        if explicit and not LABEL.fullmatch(label):
            ctx.error(f"a rule label is a name or a whole number, not '{label}'", rule.label_span,
                      hint="labels are part of parameter names (rule.LABEL.OUTPUT)")
        old = self.seen.get(label)
        if old is None:
            self.seen[label] = (rule, explicit)
            return
        first, first_explicit = old
        line = first.span.line if first.span else "?"
        if explicit and first_explicit:
            ctx.error(f"duplicate rule label '{label}' (first on line {line})", rule.label_span)
        elif explicit:
            ctx.error(f"duplicate rule label '{label}': the unlabelled rule on line {line} is "
                      f"rule {label} (its position)", rule.label_span)
        else:
            ctx.error(f"this unlabelled rule is rule {label} (its position), but the rule on "
                      f"line {line} is labelled '{label}'", ctx.head(rule.span, 4),
                      hint="give one of them another label")


def check_rules(ctx: Ctx, scope: Scope) -> None:
    """Every rule (top level and in blocks), their labels, and the mirrors."""
    labels = Labels(ctx)
    earlier: Dict[str, object] = {}
    every = {}
    for b in scope.system.blocks:
        every.setdefault(b.name, b)
    position = 0
    for item in scope.system.body:
        if isinstance(item, ir.Rule):
            position += 1
            check_rule(ctx, Env(scope), item)
            labels.add(item, position)
        elif isinstance(item, (ir.Block, ir.Mirror)):
            if item.name in earlier:
                old = earlier[item.name]
                line = old.name_span.line if old.name_span else "?"
                ctx.error(f"duplicate block name '{item.name}' (first on line {line})",
                          item.name_span)
            if isinstance(item, ir.Block):
                check_block_settings(ctx, item, scope.system.kind)
                env = Env(scope, aliases=check_aliases(ctx, scope, item))
                for r in item.rules:
                    position += 1
                    check_rule(ctx, env, r)
                    labels.add(r, position)
            else:
                check_mirror(ctx, scope, item, earlier, every)
            earlier.setdefault(item.name, item)
    scope.n_rules = position + sum(1 for b in scope.system.blocks if isinstance(b, ir.Mirror))


def check_rule(ctx: Ctx, env: Env, rule: ir.Rule) -> None:
    """A rule's condition, its consequents (each output once) and its weight in [0, 1]."""
    check_condition(ctx, env, rule.condition)
    seen: set = set()
    for c in rule.consequents:
        check_consequent(ctx, env, c, seen)
    w = rule.weight
    if w is not None and not (0.0 <= w.value <= 1.0):
        ctx.error(f"a rule weight must be in [0, 1], not {fmt(w)}", w.span)


def check_consequent(ctx: Ctx, env: Env, c, seen: set) -> None:
    """One consequent: an existing output, concluded in the way the system kind asks."""
    scope, name = env.scope, c.output
    s = scope.syms.get(name)
    if s is None:
        ctx.error(f"undefined output '{name}'", c.output_span,
                  hint=did_you_mean(name, scope.outputs))
        return
    if s.kind != "output":
        ctx.error(f"'{name}' is {s.what}, not an output", c.output_span,
                  hint=did_you_mean(name, scope.outputs))
        return
    if name in seen:
        ctx.error(f"'{name}' is concluded twice in this rule", c.output_span)
        return
    seen.add(name)
    scope.concluded.add(name)
    if name in scope.bad_outputs or scope.kind is None:
        return
    okind = scope.output_kind(name)
    if okind == "tsk":
        if isinstance(c, ir.Assign):
            _tsk_assign(ctx, env, c)
        else:
            _tsk_is(ctx, scope, c)
    elif isinstance(c, ir.Assign):
        what = "TERM" if okind in ("mamdani", "tsukamoto") else "LABEL"
        ctx.error(f"a {okind} consequent is '{name} is {what}', not an assignment", c.span)
    elif okind in ("mamdani", "tsukamoto"):
        o = scope.outputs[name]
        if c.term in scope.output_terms(name):
            scope.used_terms.add((id(o), c.term))
        else:
            ctx.error(f"'{name}' has no term '{c.term}'", c.term_span,
                      hint=did_you_mean(c.term, scope.output_terms(name)))
    else:
        o = scope.outputs[name]
        if c.hedges:
            ctx.error("a class label takes no hedges", c.span)
        if c.term not in o.classes:
            ctx.error(f"'{name}' has no class '{c.term}'", c.term_span,
                      hint=did_you_mean(c.term, o.classes)
                      or f"its classes are {quote_list(o.classes)}")


def _tsk_assign(ctx: Ctx, env: Env, c: ir.Assign) -> None:
    """`y = c0 + c1*x1 + ...`: one constant; order 0 nothing else; order 1 inputs, once each."""
    scope = env.scope
    constants = 0
    seen: Dict[str, str] = {}  # input -> the name written for it
    for lt in c.terms:
        if not math.isfinite(lt.coef.value):  # as constant(nan): nan is for default: and expect
            what = "constant" if lt.var is None else "coefficient"
            ctx.error(f"a consequent's {what} must be a finite number, not {fmt(lt.coef)}",
                      lt.coef.span or lt.span)
        if lt.var is None:
            constants += 1
            if constants == 2:
                ctx.error("a consequent has one constant term", lt.span,
                          hint="add the numbers up")
            continue
        if scope.order == 0:
            ctx.error("a tsk 0 consequent is a constant", lt.var_span,
                      hint="linear consequents (c0 + c1*x1 + ...) need 'tsk 1'")
            for x in c.terms:  # still uses of those names, for the unused-name warnings
                scope.used_names.add(env.resolve(x.var)[1] if x.var else None)
            return
        alias, target = env.resolve(lt.var)
        if target is None:
            continue
        s = scope.syms.get(target)
        if not alias and s is None:
            ctx.error(f"undefined input '{lt.var}'", lt.var_span,
                      hint=did_you_mean(lt.var, scope.readable() + list(env.aliases)))
            continue
        if not alias and s.kind not in ("input", "derived"):
            ctx.error(f"'{lt.var}' is {s.what}; a consequent multiplies inputs", lt.var_span)
            scope.used_names.add(target)
            continue
        scope.used_names.add(target)
        if target in seen:
            prev = seen[target]
            more = "" if prev == lt.var else f" (as '{prev}', which is '{target}' here)"
            ctx.error(f"'{lt.var}' appears twice in this consequent{more}", lt.var_span,
                      hint="add the coefficients up")
            continue
        seen[target] = lt.var


def _tsk_is(ctx: Ctx, scope: Scope, c: ir.IsTerm) -> None:
    """`y is [hedges] T` for a TSK output: T a constant or linear term of y (hedges
    apply to the rule's strength)."""
    o = scope.outputs[c.output]
    terms = scope.output_terms(c.output)
    t = terms.get(c.term)
    if t is None:
        ctx.error(f"'{c.output}' has no term '{c.term}'", c.term_span,
                  hint=did_you_mean(c.term, terms)
                  or "a tsk output's terms are constant(v) or linear(c0, c1, ...)")
    else:  # constant, linear, formula, or a membership of the strength (fuzzylite's)
        scope.used_terms.add((id(o), c.term))


def _binding_spans(ctx: Ctx, b: ir.Binding) -> Tuple[Optional[ir.Span], Optional[ir.Span]]:
    """The spans of a binding's alias and of its target."""
    toks = ctx.names_in(b.span)
    alias = toks[0][1] if toks else b.span
    target = toks[1][1] if len(toks) > 1 else b.span
    return alias, target


def check_aliases(ctx: Ctx, scope: Scope, block: ir.Block) -> Dict[str, Optional[str]]:
    """A block's `alias = input` bindings: new names, bound to inputs or derived inputs."""
    aliases: Dict[str, Optional[str]] = {}
    for b in block.params:
        alias_sp, target_sp = _binding_spans(ctx, b)
        if b.alias in aliases:
            ctx.error(f"duplicate alias '{b.alias}' in block '{block.name}'", alias_sp)
            continue
        s = scope.syms.get(b.alias)
        if s is not None:
            ctx.error(f"alias '{b.alias}' shadows {s.the} '{b.alias}'", alias_sp,
                      hint="give the alias another name")
        aliases[b.alias] = _input_target(ctx, scope, b.target, target_sp)
    return aliases


def _input_target(ctx: Ctx, scope: Scope, name: str, span) -> Optional[str]:
    """name when it is an input or a derived input; else report it and return None."""
    t = scope.syms.get(name)
    if t is None:
        ctx.error(f"undefined input '{name}'", span, hint=did_you_mean(name, scope.readable()))
        return None
    if t.kind not in ("input", "derived"):
        ctx.error(f"'{name}' is {t.what}; an alias stands for an input", span)
        return None
    return name


# ---------------------------------------------------------------- mirrors


def is_nodes(e) -> Iterator[ir.Is]:
    """The `x is T` tests written in a condition (named conditions are not entered)."""
    e = ir.strip_parens(e) if e is not None else None
    if isinstance(e, ir.Is):
        yield e
    elif isinstance(e, ir.Not):
        yield from is_nodes(e.operand)
    elif isinstance(e, (ir.And, ir.Or)):
        for x in e.operands:
            yield from is_nodes(x)


def _names_used(block: ir.Block) -> List[str]:
    """The names a block's rules test or multiply, in order of first use."""
    out: List[str] = []
    for r in block.rules:
        names = [n.var for n in is_nodes(r.condition)]
        for c in r.consequents:
            if isinstance(c, ir.Assign):
                names += [lt.var for lt in c.terms if lt.var is not None]
        for n in names:
            if n not in out:
                out.append(n)
    return out


def check_mirror(ctx: Ctx, scope: Scope, m: ir.Mirror, earlier: dict, every: dict) -> None:
    """`block NAME = mirror SOURCE(alias = input, ...), negate OUT, ...`."""
    src = earlier.get(m.source)
    if src is None:
        later = every.get(m.source)
        if later is m:
            ctx.error("a mirror cannot mirror itself", m.source_span)
        elif later is not None:
            line = later.name_span.line if later.name_span else "?"
            ctx.error(f"block '{m.source}' is defined later (line {line}); a mirror's source "
                      "must come before it", m.source_span)
            src = later
        else:
            ctx.error(f"undefined block '{m.source}'", m.source_span,
                      hint=did_you_mean(m.source, [b for b in every if b != m.name]))
    if isinstance(src, ir.Mirror):
        ctx.error(f"'{m.source}' is a mirror; mirror the block it mirrors ('{src.source}')",
                  m.source_span)
        src = None
    mapping, target_spans = _check_mapping(ctx, scope, m, src)
    if src is not None:
        _check_mirror_terms(ctx, scope, src, mapping, target_spans)
    _check_negate(ctx, scope, m, src)


def _check_mapping(ctx: Ctx, scope: Scope, m: ir.Mirror, src: Optional[ir.Block]):
    """The mapping names exactly the source's aliases (or inputs its rules use), bound to inputs."""
    src_aliases: List[str] = []
    for b in (src.params if src else ()):
        if b.alias not in src_aliases:
            src_aliases.append(b.alias)
    uses = [n for n in _names_used(src)
            if scope.kind_of(n) in ("input", "derived")] if src else []
    mapping: Dict[str, Optional[str]] = {}
    spans: Dict[str, Optional[ir.Span]] = {}
    for b in m.mapping:
        alias_sp, target_sp = _binding_spans(ctx, b)
        if b.alias in mapping:
            ctx.error(f"'{b.alias}' is mapped twice", alias_sp)
            continue
        if src is not None and src_aliases and b.alias not in src_aliases:
            ctx.error(f"'{b.alias}' is not an alias of block '{src.name}'", alias_sp,
                      hint=did_you_mean(b.alias, src_aliases)
                      or f"its aliases are {quote_list(src_aliases)}")
        elif src is not None and not src_aliases and b.alias not in uses:
            ctx.error(f"'{b.alias}' is not an input that block '{src.name}' uses", alias_sp,
                      hint=did_you_mean(b.alias, uses)
                      or (f"it uses {quote_list(uses)}" if uses else None))
        target = _input_target(ctx, scope, b.target, target_sp)
        if target is not None:
            scope.used_names.add(target)
        mapping[b.alias] = target
        spans[b.alias] = target_sp
    if src is not None and src_aliases:
        missing = [a for a in src_aliases if a not in mapping]
        if missing:
            ctx.error(f"this mirror does not map {quote_list(missing)}", m.source_span,
                      hint=f"a mirror maps every alias of block '{src.name}': "
                      f"{', '.join(src_aliases)}")
    elif src is not None and not m.mapping:
        ctx.warn(f"this mirror maps nothing: it repeats block '{src.name}' as it is",
                 m.source_span)
    return mapping, spans


def _check_mirror_terms(ctx: Ctx, scope: Scope, src: ir.Block, mapping, spans) -> None:
    """Every term a mirrored rule tests on a rebound name exists on the new input."""
    reported = set()
    for r in src.rules:
        for node in is_nodes(r.condition):
            target = mapping.get(node.var)
            if target is None:
                continue
            terms = scope.terms_of(target)
            if terms is None:
                continue
            if node.term in terms:
                scope.use_term(target, node.term)
            elif (node.var, node.term) not in reported:
                reported.add((node.var, node.term))
                ctx.error(f"mirror maps {node.var} to {target}, but {target} has no term "
                          f"'{node.term}'", spans.get(node.var),
                          hint=f"block '{src.name}' tests '{node.var} is {node.term}'"
                          + (f" on line {node.span.line}" if node.span else ""))


def _check_negate(ctx: Ctx, scope: Scope, m: ir.Mirror, src: Optional[ir.Block]) -> None:
    """`negate` lists numeric outputs that the source block concludes, once each."""
    if not m.negate:
        return
    toks = ctx.names_in(m.span)
    spans = [sp for _, sp in toks[-len(m.negate):]]
    spans += [m.span] * (len(m.negate) - len(spans))
    if scope.kind not in ("tsk", None):
        kw = toks[-len(m.negate) - 1][1] if len(toks) > len(m.negate) else m.span
        ctx.error("only a tsk system's consequents can be negated", kw)
        return
    concluded = {c.output for r in (src.rules if src else ()) for c in r.consequents}
    seen = set()
    for name, sp in zip(m.negate, spans):
        if name in seen:
            ctx.error(f"'{name}' is negated twice", sp)
            continue
        seen.add(name)
        s = scope.syms.get(name)
        if s is None:
            ctx.error(f"undefined output '{name}'", sp, hint=did_you_mean(name, scope.outputs))
        elif s.kind != "output":
            ctx.error(f"'{name}' is {s.what}, not an output", sp)
        elif scope.outputs[name].classes:
            ctx.error(f"'{name}' is a classification output; only numeric outputs can be "
                      "negated", sp)
        elif src is not None and name not in concluded:
            ctx.error(f"block '{src.name}' does not conclude '{name}'", sp)


# ---------------------------------------------------------------- warnings


def warn_unused(ctx: Ctx, scope: Scope) -> None:
    """Warnings: no rules; inputs, derived inputs, conditions, domains, terms nothing uses;
    outputs no rule concludes."""
    system = scope.system
    if scope.n_rules == 0:
        ctx.warn(f"system '{system.name}' has no rules", system.name_span)
        return
    used_domains = {d.domain for d in system.body
                    if isinstance(d, (ir.Input, ir.Let)) and d.domain is not None}
    # a `linear` output term that a rule uses reads every (real) input
    linear_used = any(t.kind == "linear" and (id(o), t.name) in scope.used_terms
                      for o in system.outputs for t in o.terms)
    for name, s in scope.syms.items():
        if s.kind == "input" and linear_used:
            continue
        if s.kind in ("input", "derived", "condition") and name not in scope.used_names:
            what = {"input": "input", "derived": "derived input", "condition": "condition"}
            ctx.warn(f"{what[s.kind]} '{name}' is never used", s.span)
        elif s.kind == "domain" and name not in used_domains:
            ctx.warn(f"domain '{name}' is never used", s.span)
        elif s.kind == "output" and name not in scope.concluded and \
                name not in scope.bad_outputs:
            ctx.warn(f"no rule concludes '{name}'", s.span)
    for item in system.body:
        owner = _term_owner_name(scope, item)
        if owner is None or (isinstance(item, ir.Domain) and item.name not in used_domains):
            continue
        seen = set()
        for t in item.terms:
            if t.name not in seen and (id(item), t.name) not in scope.used_terms \
                    and id(t) not in scope.bad_terms:
                ctx.warn(f"term '{t.name}' of '{owner}' is never used", t.name_span)
            seen.add(t.name)


def _term_owner_name(scope: Scope, item) -> Optional[str]:
    """The name a declaration's terms are reported under, or None if its terms are not checked."""
    if isinstance(item, ir.Domain):
        return item.name
    if isinstance(item, ir.Input) and item.names and item.domain is None:
        return item.names[0]
    if isinstance(item, ir.Let) and item.domain is None and item.name not in scope.conditions:
        return item.name
    if isinstance(item, ir.Output) and not item.classes and item.name not in scope.bad_outputs:
        return item.name
    return None
