"""A system's rules in expanded order: plain rules, block rules, mirrors.

`expand_rules(system)` lists every rule the system evaluates, in source order,
with a mirror's rules standing where the mirror is declared. Each carries

  label   the rule's label: as written, else its 1-based position among the
          system's rules (mirrors excluded); a mirror's rules are `NAME.LABEL`
  env     how names written in the rule resolve (alias -> variable); a name
          not in env means itself
  negate  outputs whose consequent coefficients are multiplied by -1
  norms   the block's own `and:`, `or:`, `implication:` (a mirror's rules
          keep their source block's); the system's settings otherwise
  activation  the block's `activation:` (a mirror's rules keep their source's,
          applied among the mirror's own rules); None: general

Scoping: aliases rebind the names written in the rule itself (`x is T`
conditions and linear consequents). Named conditions and derived inputs are
global definitions and are not rebound by a block or a mirror.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Dict, FrozenSet, List, Optional, Tuple

from .. import ir
from ..errors import Diagnostic, FzError


@dataclass(frozen=True)
class ExpandedRule:
    label: str
    rule: ir.Rule
    env: Dict[str, str] = field(default_factory=dict)
    negate: FrozenSet[str] = frozenset()
    block: Optional[str] = None  # the block (or mirror) it came from
    norms: Tuple[Tuple[str, str], ...] = ()  # its block's own (key, word): and, or, implication
    activation: Optional[Tuple] = None  # its block's activation_of(...), None: general

    def norm(self, key: str, default: str) -> str:
        """The rule's `key` norm: its block's, else the system's `default`."""
        return dict(self.norms).get(key, default)

    def resolve(self, name: str) -> str:
        return self.env.get(name, name)


def activation_of(st: ir.Setting) -> Optional[Tuple]:
    """(method, rules, comparator, threshold) of a checked `activation:` setting,
    None for general. fuzzylite's defaults: 1 rule, threshold 0, comparator ge."""
    name, args = str(st.value), st.args
    if name == "general":
        return None
    rules, cmp, thr = 1, "ge", 0.0
    if name in ("first", "last", "highest", "lowest") and args:
        rules = int(args[0].value)
        if len(args) > 1:
            thr = float(args[1].value)
    elif name == "threshold":
        cmp, thr = str(args[0]), float(args[1].value)
    return name, rules, cmp, thr


def block_activation(b: ir.Block) -> Optional[Tuple]:
    st = next((x for x in b.settings if x.key == "activation"), None)
    return None if st is None else activation_of(st)


def enabled(settings) -> bool:
    """False for a declaration or block that says `enabled: no` (fuzzylite's
    `enabled: false`)."""
    return not any(st.key == "enabled" and st.value == "no" for st in settings)


def _drop_disabled(system: ir.System, rules: List[ExpandedRule]) -> List[ExpandedRule]:
    """A disabled block's rules are not evaluated; a consequent on a disabled output
    does nothing (the rule is still there: it counts in its block's activation)."""
    off = {o.name for o in system.outputs if not enabled(o.settings)}
    dead = {b.name for b in system.blocks if isinstance(b, ir.Block) and not enabled(b.settings)}
    out = []
    for r in rules:
        if r.block in dead:  # (a mirror of it is a block of its own)
            continue
        if any(c.output in off for c in r.rule.consequents):
            kept = tuple(c for c in r.rule.consequents if c.output not in off)
            r = replace(r, rule=replace(r.rule, consequents=kept))
        out.append(r)
    return out


def _err(msg, span=None):
    """An FzError at span (line and column; the IR keeps no file name)."""
    if span is None:
        return FzError(msg)
    return FzError(Diagnostic(msg, line=span.line, col=span.col))


def expand_rules(system: ir.System, disabled: bool = False) -> List[ExpandedRule]:
    """Every rule of `system` in evaluation order (see the module doc); `disabled`:
    with disabled blocks' rules and consequents on disabled outputs (an export's)."""
    blocks = {}
    for b in system.blocks:
        if b.name in blocks:
            raise _err(f"two blocks are named '{b.name}'", b.span)
        blocks[b.name] = b

    # labels of written rules, by position among the system's rules
    own: Dict[str, List[ExpandedRule]] = {}
    position = 0
    top: Dict[int, ExpandedRule] = {}
    for i, item in enumerate(system.body):
        if isinstance(item, ir.Rule):
            position += 1
            top[i] = ExpandedRule(item.label or str(position), item)
        elif isinstance(item, ir.Block):
            env = {}
            for p in item.params:
                if p.alias in env:
                    raise _err(f"block '{item.name}' binds '{p.alias}' twice", p.span)
                env[p.alias] = p.target
            rules = []
            norms = tuple((st.key, str(st.value)) for st in item.settings
                          if st.key != "activation")
            act = block_activation(item)
            for r in item.rules:
                position += 1
                rules.append(ExpandedRule(r.label or str(position), r, dict(env), frozenset(),
                                          item.name, norms, act))
            own[item.name] = rules

    memo: Dict[str, List[ExpandedRule]] = {}

    def mirrored(m: ir.Mirror, visiting: tuple) -> List[ExpandedRule]:
        if m.name in memo:
            return memo[m.name]
        if m.name in visiting:
            raise _err(f"mirror '{m.name}' mirrors itself (through {' -> '.join(visiting)})",
                       m.span)
        src = blocks.get(m.source)
        if src is None:
            raise _err(f"mirror '{m.name}': no block named '{m.source}'", m.span)
        mapping = {}
        for b in m.mapping:
            if b.alias in mapping:
                raise _err(f"mirror '{m.name}' maps '{b.alias}' twice", b.span)
            mapping[b.alias] = b.target
        if isinstance(src, ir.Block):
            source_rules = own[src.name]
            aliases = [p.alias for p in src.params]
        else:
            source_rules = mirrored(src, visiting + (m.name,))
            aliases = []
        if aliases and set(mapping) != set(aliases):
            raise _err(f"mirror '{m.name}' must map exactly the aliases of '{src.name}' "
                       f"({', '.join(aliases)}), not ({', '.join(mapping) or 'none'})", m.span)
        out = []
        for r in source_rules:
            if aliases:
                env = dict(mapping)
            else:
                # maps input names to input names, after the source's own env
                keys = set(r.env) | set(mapping)
                env = {k: mapping.get(r.resolve(k), r.resolve(k)) for k in keys}
            out.append(ExpandedRule(f"{m.name}.{r.label}", r.rule, env,
                                    r.negate ^ frozenset(m.negate), m.name, r.norms,
                                    r.activation))
        memo[m.name] = out
        return out

    expanded: List[ExpandedRule] = []
    for i, item in enumerate(system.body):
        if isinstance(item, ir.Rule):
            expanded.append(top[i])
        elif isinstance(item, ir.Block):
            expanded.extend(own[item.name])
        elif isinstance(item, ir.Mirror):
            expanded.extend(mirrored(item, ()))
    seen = set()
    for r in expanded:
        if r.label in seen:
            raise _err(f"two rules are labelled '{r.label}'", r.rule.span)
        seen.add(r.label)
    return expanded if disabled else _drop_disabled(system, expanded)
