"""`fzc plot` (fzc/plot.py): the membership curves as drawn, read back from the
figure's Line2D data (matplotlib's Agg canvas): heights, formula terms."""

import numpy as np
import pytest
from click.testing import CliRunner

pytest.importorskip("matplotlib")

import fzc
from fzc.plot import membership_figure, plot_memberships
from fzc.sim.cli import plot
from fzc.terms import membership

TEXT = """\
system s: tsk 0
  input a in [0, 1]
    lo = formula(1 - x)
    sq = formula(x*x)
    hi = 0.8*ramp(0.3, 1)
    hi2 = 0.8*ramp(0.3, 1)
    full = ramp(0.3, 1)
  input u in [0, 10]
    dep = formula(x*a)
    mid = 0.5*gauss(5, 2)
  output y in [0, 1]
  rule 1: if a is lo or a is sq then y = 0
  rule 2: if a is hi or a is hi2 or a is full then y = 1
  rule 3: if u is dep or u is mid then y = 1
"""


def curves(ax):
    """Label -> (x, y) of every line drawn in a panel."""
    return {ln.get_label(): (np.asarray(ln.get_xdata()), np.asarray(ln.get_ydata()))
            for ln in ax.get_lines()}


@pytest.fixture
def fig():
    return membership_figure(fzc.load_text(TEXT, "p.fz"))


def test_heights_scale_the_drawn_curves(fig):
    a, u = fig.axes
    got = curves(a)
    x, hi = got["hi, hi2"]  # equal terms are one curve, labelled with both names
    _, full = got["full"]
    assert np.allclose(full, membership("ramp", x, (0.3, 1.0)))
    assert np.allclose(hi, 0.8 * full)
    assert hi.max() == pytest.approx(0.8) and full.max() == pytest.approx(1.0)
    # a height makes another curve than the same kind without one
    assert "hi, hi2, full" not in got
    xu, mid = curves(u)["mid"]
    assert mid.max() == pytest.approx(0.5, abs=1e-4)
    assert np.allclose(mid, 0.5 * membership("gauss", xu, (5.0, 2.0)))


def test_formula_terms_of_x_are_drawn_the_others_noted(fig):
    a, u = fig.axes
    got = curves(a)
    x, lo = got["lo"]
    assert np.allclose(lo, 1 - x)
    assert np.allclose(got["sq"][1], x * x)
    # `dep` reads the input a: no curve, a note in its panel says why
    assert set(curves(u)) == {"mid"}
    notes = [t.get_text() for t in u.texts if t.get_text().startswith("not drawn")]
    assert notes == ["not drawn: dep: formula(x*a) reads a, not x alone"]
    assert not [t for t in a.texts if t.get_text().startswith("not drawn")]


def test_fzc_plot_writes_the_figure_without_traceback(tmp_path):
    src = tmp_path / "p.fz"
    src.write_text(TEXT)
    out = tmp_path / "p.png"
    r = CliRunner().invoke(plot, [str(src), "-o", str(out)])
    assert r.exit_code == 0, r.output
    assert "Traceback" not in r.output and "2 panels" in r.output
    assert out.read_bytes()[:4] == b"\x89PNG"
    assert plot_memberships(fzc.load(src), tmp_path / "q.png") == 2


def test_a_figure_is_not_written_to_a_file_named_dash(tmp_path, monkeypatch):
    """`-` is standard output elsewhere (--json -, compile -o -); a figure is binary, so
    `fzc plot -o -` and `fzc sim --plot -` refuse it (exit 1) and make no file '-'."""
    from fzc.sim.cli import sim

    from conftest import RULES

    monkeypatch.chdir(tmp_path)
    src = tmp_path / "p.fz"
    src.write_text(TEXT)
    r = CliRunner().invoke(plot, [str(src), "-o", "-"])
    assert r.exit_code == 1 and "error: -o -: a figure is not written to standard output" \
        in r.output
    world = RULES.parent / "worlds" / "phase1.toml"
    r = CliRunner().invoke(sim, [str(world), "--rules", str(RULES), "--plot", "-"])
    assert r.exit_code == 1 and "error: --plot -: a figure is not written" in r.output
    assert "robot" not in r.output  # refused before the episode
    assert not (tmp_path / "-").exists() and "Traceback" not in r.output


@pytest.mark.parametrize("suffix", ["png", "svg", "pdf"])
def test_the_same_figure_is_the_same_bytes(tmp_path, suffix):
    """No creation date, no random ids: a plot diffs clean in review, in any format."""
    src = tmp_path / "p.fz"
    src.write_text(TEXT)
    outs = [tmp_path / f"{k}.{suffix}" for k in "ab"]
    for out in outs:
        assert CliRunner().invoke(plot, [str(src), "-o", str(out)]).exit_code == 0
    assert outs[0].read_bytes() == outs[1].read_bytes()


def test_an_infinite_range_is_drawn_over_its_sets():
    from fzc.terms import view_range

    m = fzc.load_text("system s: tsk 0\n  input x in [-inf, 0]\n    a = gauss(-6, 2)\n"
                      "    b = trapezoid(-inf, -inf, -3, -1)\n  output y in [0, 1]\n"
                      "  rule: if x is a then y = 1\n  rule: if x is b then y = 0\n", "i.fz")
    (ax,) = membership_figure(m).axes
    lo, hi = ax.get_xlim()
    # the finite positions -6, -3, -1 and the range's end 0, one spread (6) below
    assert (lo, hi) == pytest.approx(view_range(float("-inf"), 0.0, m.system().input_decls[0].terms))
    assert (lo, hi) == pytest.approx((-12.0, 0.0))
    assert np.all(np.isfinite(curves(ax)["a"][0]))


def test_a_world_plot_shows_a_path_that_left_the_box():
    """The paper's stack does not stop a robot at a wall: its path out is drawn."""
    from types import SimpleNamespace as NS

    from fzc.plot import plot_world
    from fzc.sim.world import parse_world

    w = parse_world("[world]\nsize = [100, 50]\n[scenario]\ntarget = [90, 40]\n"
                    "starts = [[10, 10, 0]]\n")
    inside = NS(trajectory=np.array([[10.0, 10.0, 0], [50, 20, 0]]), arrived_step=None,
                collisions=0)
    out = NS(trajectory=np.array([[10.0, 10.0, 0], [120, -30, 0]]), arrived_step=None,
             collisions=3)

    def limits(r):
        ax = plot_world(w, NS(robots=[r], arrivals=[None], all_arrived=False)).axes[0]
        return ax.get_xlim(), ax.get_ylim()

    (x0, x1), (y0, y1) = limits(inside)
    assert x0 < 0 < 100 < x1 < 103 and y0 < 0 < 50 < y1 < 52  # the box, a margin round it
    (x0, x1), (y0, y1) = limits(out)
    assert x1 > 120 and y0 < -30 and y1 > 50
