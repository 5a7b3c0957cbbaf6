"""The per-system summary that `fzc compile` prints."""

from __future__ import annotations

from . import ir


def rule_count(system: ir.System) -> int:
    """Rules as evaluated: written rules plus the rules each mirror repeats."""
    blocks = {b.name: b for b in system.blocks if isinstance(b, ir.Block)}
    n = 0
    for item in system.body:
        if isinstance(item, ir.Rule):
            n += 1
        elif isinstance(item, ir.Block):
            n += len(item.rules)
        elif isinstance(item, ir.Mirror) and item.source in blocks:
            n += len(blocks[item.source].rules)
    return n


def term_count(system: ir.System) -> int:
    """Distinct term definitions (a domain's terms count once)."""
    n = 0
    for item in system.body:
        if isinstance(item, (ir.Domain, ir.Input, ir.Let, ir.Output)):
            n += len(item.terms)
    return n


def summarize(module, system: ir.System) -> str:
    kind = f"tsk {system.order}" if system.kind == "tsk" else system.kind
    params = [p for p in module.parameters(system.name)]
    tunable = sum(p.tunable for p in params)
    n_in = len(system.input_names)
    n_der = len(system.derived)
    n_out = len(system.outputs)
    ins = f"{n_in} input{'s' if n_in != 1 else ''}"
    if n_der:
        ins += f" (+{n_der} derived)"
    return (f"system {system.name} ({kind}): {ins}, {n_out} output{'s' if n_out != 1 else ''}, "
            f"{rule_count(system)} rules, {term_count(system)} terms, "
            f"{tunable} tunable parameters (of {len(params)})")
