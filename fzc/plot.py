"""Figures, headless (matplotlib's Agg canvas; pyplot and its global state are
never touched): the membership functions of a rule file's inputs (the
paper's Figs 11-12) and a world with its trajectories (Figs 8-10).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Optional

import numpy as np

from . import ir
from .errors import Diagnostic, FzError
from .terms import view_range


def _figure(w: float, h: float):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h), dpi=110)
    FigureCanvasAgg(fig)
    return fig


def check_format(path, option: str = "--plot") -> None:
    """Before the work that makes a figure: an FzError unless matplotlib writes
    `path`'s suffix (none: PNG)."""
    from matplotlib.backend_bases import FigureCanvasBase

    _refuse_stdout(path, option)
    fmt = Path(str(path)).suffix.lstrip(".").lower() or "png"
    kinds = FigureCanvasBase.get_supported_filetypes()
    if fmt not in kinds:
        raise FzError(Diagnostic(f"{option}: cannot write a .{fmt} figure", str(path),
                                 hint="formats: " + ", ".join(sorted(kinds))))


def _refuse_stdout(path, option: Optional[str] = None) -> None:
    """A figure is binary (PNG by default): `-` does not send it to standard output,
    where a terminal would show its bytes, and it is never a file named `-`."""
    if str(path) == "-":
        raise FzError(f"{option + ' ' if option else ''}-: a figure is not written to "
                      "standard output; name a file (out.png, out.svg, ...), or "
                      "/dev/stdout to pipe it")
    from .cliutil import refuse_empty

    refuse_empty(path, option or "the figure's path")


def _save(fig, path) -> None:
    _refuse_stdout(path)
    try:
        import io

        from .cliutil import write_atomic

        import matplotlib

        buf = io.BytesIO()
        fmt = Path(str(path)).suffix.lstrip(".").lower() or "png"
        # no dates and no random ids: the same figure is the same bytes in every format
        meta = {"pdf": {"CreationDate": None}, "svg": {"Date": None},
                "ps": {"CreationDate": None}, "eps": {"CreationDate": None}}.get(fmt)
        with matplotlib.rc_context({"svg.hashsalt": "fzc"}):
            fig.savefig(buf, format=fmt, **({"metadata": meta} if meta else {}))
        write_atomic(Path(str(path)), buf.getvalue())
    except OSError as e:
        raise FzError(Diagnostic(f"cannot write the figure: {e.strerror or e}", str(path)))
    except ValueError as e:
        raise FzError(Diagnostic(f"cannot write the figure: {e}", str(path)))


# ---------------------------------------------------------------- memberships

def _input_panels(system):
    """(title, range, unit, terms) for each input declaration with terms; inputs
    that share a domain share one panel (their terms are one set)."""
    domains = {d.name: d for d in system.domains}
    panels, seen = [], set()
    for decl in system.input_decls:
        if decl.domain is not None:
            d = domains[decl.domain]
            names = [n for n in decl.names]
            key = ("domain", d.name)
            title = f"{', '.join(names)} ({d.name})"
            rng, unit, terms = d.range, d.unit, d.terms
        else:
            key = ("input", decl.names)
            title = ", ".join(decl.names)
            rng, unit, terms = decl.range, decl.unit, decl.terms
        if key in seen or not terms:
            continue
        seen.add(key)
        panels.append((title, view_range(rng.lo.value, rng.hi.value, terms), unit, terms))
    return panels


def _curve(term, x, reference):
    """(y, why): a term's membership over x, its height included, or (None, the
    reason it cannot be drawn). A `formula(...)` term that reads only `x` is
    evaluated with the reference evaluator (`reference()` gives the system's)."""
    from .format import format_expr
    from .terms import FORMULA, KINDS, OUTPUT_ONLY, membership

    if term.kind == FORMULA:
        if term.formula is None:
            return None, "an empty formula"
        others = sorted(set(ir.names_in(term.formula)) - {"x"})
        if others:
            return None, (f"formula({format_expr(term.formula)}) reads "
                          f"{', '.join(others)}, not x alone")
        with np.errstate(all="ignore"):
            return np.asarray(reference()._formula(term, {"x": x}, x), dtype=float), None
    kind = KINDS.get(term.kind)
    if kind is None or term.kind in OUTPUT_ONLY:
        return None, f"{term.kind}(...) is not a membership function"
    try:
        y = membership(term.kind, x, term.args)
    except (NotImplementedError, ValueError, TypeError) as e:
        return None, f"{term.kind}(...): {e}"
    h = 1.0 if term.height is None else float(term.height.value)
    return (y if term.height is None else h * y), None


def _curve_key(t):
    """Terms with equal contents are one curve (labelled with all their names)."""
    h = 1.0 if t.height is None else float(t.height.value)
    return (t.kind, tuple(float(getattr(a, "value", a)) for a in t.args), h, t.formula)


def membership_figure(module):
    """The figure of plot_memberships: one Axes per panel, one Line2D per drawn
    curve (its label the names of its terms), a note in the panel naming the
    terms that cannot be drawn (a formula that reads other inputs)."""
    panels = [(s, p) for s in module.systems for p in _input_panels(s)]
    if not panels:
        raise FzError(Diagnostic("nothing to plot: no inputs with terms", module.path))
    cols = 2 if len(panels) > 1 else 1
    rows = math.ceil(len(panels) / cols)
    fig = _figure(6.0 * cols, 2.6 * rows)
    refs = {}

    def reference_of(system):
        def get():
            if system.name not in refs:
                from .compile.reference import Reference
                refs[system.name] = Reference(system)
            return refs[system.name]
        return get

    for i, (system, (title, (lo, hi), unit, terms)) in enumerate(panels):
        ax = fig.add_subplot(rows, cols, i + 1)
        x = np.linspace(lo, hi, 600)
        same = {}
        for t in terms:
            same.setdefault(_curve_key(t), []).append(t)
        top, bottom, skipped = 1.0, 0.0, []
        for group in same.values():
            names = ", ".join(t.name for t in group)
            y, why = _curve(group[0], x, reference_of(system))
            if y is None:
                skipped.append(f"{names}: {why}")
                continue
            line, = ax.plot(x, y, lw=1.4, label=names)
            if np.any(np.isfinite(y)):
                k = int(np.nanargmax(y))
                top, bottom = max(top, float(np.nanmax(y))), min(bottom, float(np.nanmin(y)))
            else:
                k = 0
            ax.annotate(names, (x[k], y[k] if np.isfinite(y[k]) else 0.0), xytext=(0, 3),
                        textcoords="offset points", ha="center", fontsize=7,
                        color=line.get_color())
        if skipped:
            ax.text(0.01, 0.98, "not drawn: " + "; ".join(skipped), transform=ax.transAxes,
                    ha="left", va="top", fontsize=6, color="0.35", wrap=True)
        ax.set_xlim(lo, hi)
        ax.set_ylim(bottom - 0.12 * (top - bottom) * (bottom < 0), 1.12 * top)
        ax.set_title(f"{system.name}: {title}", fontsize=9)
        ax.set_xlabel(unit or "", fontsize=8)
        ax.tick_params(labelsize=7)
    fig.tight_layout()
    return fig


def plot_memberships(module, path, option: str = "-o") -> int:
    """Draw every input's terms (one panel per input or shared domain) into path,
    heights scaled (`0.8*gauss(...)` peaks at 0.8) and formula terms of x alone
    included; returns the number of panels. `option` names path in errors."""
    check_format(path, option)
    fig = membership_figure(module)
    _save(fig, path)
    return len(fig.axes)


# ---------------------------------------------------------------- worlds

def _draw_obstacles(ax, world) -> None:
    from matplotlib.patches import Circle, Polygon

    for ob in world.obstacles:
        moving = ob.motion is not None
        style = dict(facecolor="0.55" if not moving else "0.8", edgecolor="0.25", lw=0.8,
                     hatch="//" if moving else None, zorder=2)
        if ob.kind == "polygon":
            ax.add_patch(Polygon(ob.points, closed=True, **style))
        elif ob.kind == "circle":
            ax.add_patch(Circle(ob.center, ob.radius, **style))
        else:
            (ax_, ay_), (bx_, by_) = ob.points
            ax.plot([ax_, bx_], [ay_, by_], color="0.25", lw=2, zorder=2)
        if moving and ob.motion.waypoints:
            loop = [ob.reference, *ob.motion.waypoints, ob.reference]
            ax.plot(*zip(*loop), ls=":", color="0.4", lw=0.8, zorder=2)


def plot_world(world, result=None, path=None, title: Optional[str] = None) -> None:
    """The map (walls, obstacles as drawn at step 0, target and d_miss circle,
    starts) and, given an EpisodeResult with records, every robot's path: a
    dot where it arrived, a cross where it was when the episode ended."""
    from matplotlib.patches import Circle, Rectangle

    W, H = world.size
    # the figure follows the box's proportions, within 1:4 either way (a long thin box
    # would otherwise give a figure of no height); the axes keep the true aspect
    fig = _figure(7.0, 7.0 * min(4.0, max(0.25, H / W)) if W else 7.0)
    ax = fig.add_subplot(1, 1, 1)
    ax.add_patch(Rectangle((0, 0), W, H, fill=False, lw=1.5, edgecolor="k"))
    _draw_obstacles(ax, world)
    sc = world.scenario
    targets = [sc.target] + [p for _, p in sc.retarget]
    for k, (tx, ty) in enumerate(targets):
        ax.add_patch(Circle((tx, ty), sc.d_miss, fill=False, ls="--", edgecolor="tab:red"))
        if sc.approach == "lanes":  # the ring the robots go round to their lanes
            ax.add_patch(Circle((tx, ty), sc.lane_ring, fill=False, ls=":", lw=0.8,
                                edgecolor="tab:red"))
            if sc.lane_hold:  # where they wait for the team
                ax.add_patch(Circle((tx, ty), sc.lane_hold, fill=False, ls="-.", lw=0.6,
                                    edgecolor="tab:red"))
        ax.plot(tx, ty, marker="*", ms=14 if k == 0 else 10, color="tab:red", zorder=5)
    colours = [f"C{i % 10}" for i in range(len(sc.starts))]
    for i, (x, y, h) in enumerate(sc.starts):
        ax.plot(x, y, marker=(3, 0, math.degrees(h) - 90), ms=6, color=colours[i], zorder=4)
    x0, y0, x1, y1 = 0.0, 0.0, W, H  # the view: the box, and any path that left it
    if result is not None:
        for i, r in enumerate(result.robots):
            if r.trajectory is None:
                continue
            tr = r.trajectory
            ax.plot(tr[:, 0], tr[:, 1], lw=1.0, color=colours[i], zorder=3)
            ax.plot(tr[-1, 0], tr[-1, 1], marker="o" if r.arrived_step is not None else "x",
                    ms=4, color=colours[i], zorder=4)
            if len(tr):
                x0, x1 = min(x0, float(tr[:, 0].min())), max(x1, float(tr[:, 0].max()))
                y0, y1 = min(y0, float(tr[:, 1].min())), max(y1, float(tr[:, 1].max()))
    ax.set_xlim(x0 - 0.02 * (x1 - x0), x1 + 0.02 * (x1 - x0))
    ax.set_ylim(y0 - 0.02 * (y1 - y0), y1 + 0.02 * (y1 - y0))
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if title is None:
        title = world.name
        if result is not None:
            k = sum(a is not None for a in result.arrivals)
            title += f": {k}/{len(result.robots)} arrived"
            if result.all_arrived:
                title += (f", spread {result.arrival_spread:.2f}, "
                          f"completion {result.completion_step:.1f} steps")
            title += f", {sum(r.collisions for r in result.robots)} collisions"
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    if path is not None:
        _save(fig, path)
    return fig
