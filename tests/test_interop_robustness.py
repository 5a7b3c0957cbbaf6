"""Bad input to `fzc import` / `fzc export` found by fuzzing: each is a located
one-line error (or a documented default), exit 1, never a traceback or an
internal error (exit 3)."""

from __future__ import annotations

import pytest
from click.testing import CliRunner

from fzc.interop.cli import export_cmd, import_cmd

from conftest import RULES
from test_interop_fis import TIPPER_FIS
from test_interop_fll import FLL


def run(cmd, *args):
    r = CliRunner().invoke(cmd, list(args))
    assert "Traceback" not in r.output and "internal error" not in r.output, r.output
    assert r.exception is None or isinstance(r.exception, SystemExit), r.exception
    return r


def where(text: str, line_start: str, word: str):
    """(line, col) of `word` on the first line of `text` that starts with `line_start`."""
    lines = text.split("\n")
    n = next(k for k, x in enumerate(lines) if x.startswith(line_start))
    return n + 1, lines[n].index(word) + 1


# ---------------------------------------------------------------- 1: duplicate names

DUP_OUTPUT = """\
OutputVariable: alpha1
  defuzzifier: WeightedAverage TakagiSugeno
OutputVariable: alphan
OutputVariable: alphan
  defuzzifier: WeightedAverage TakagiSugeno
"""


def test_a_repeated_output_header_is_a_duplicate_name_at_its_line(tmp_path):
    src = tmp_path / "dup.fll"
    src.write_text(DUP_OUTPUT)
    r = run(import_cmd, str(src))
    assert r.exit_code == 1 and r.stdout == ""
    assert f"{src}:4:1: error: two variables are named 'alphan'" in r.stderr


def test_a_repeated_input_in_a_fis_file_is_a_duplicate_name_too(tmp_path):
    src = tmp_path / "dup.fis"
    src.write_text(TIPPER_FIS.replace("Name='food'", "Name='service'"))
    r = run(import_cmd, str(src))
    line, _ = where(TIPPER_FIS, "Name='food'", "Name")
    assert r.exit_code == 1
    assert f"{src}:{line}:1: error: two variables are named 'service'" in r.stderr


# ---------------------------------------------------------------- 2: unwritable -o


def test_import_to_a_missing_folder_cannot_write(tmp_path):
    src = tmp_path / "e.fll"
    src.write_text(FLL)
    out = tmp_path / "nodir" / "e.fz"
    r = run(import_cmd, str(src), "-o", str(out))
    assert r.exit_code == 1 and r.stdout == ""
    assert r.stderr.strip() == f"{out}: error: cannot write: No such file or directory"


def test_export_to_a_missing_folder_cannot_write(tmp_path):
    out = tmp_path / "nodir" / "flc2.fll"
    r = run(export_cmd, str(RULES / "flc2.fz"), "--to", "fll", "--lossy", "-o", str(out))
    assert r.exit_code == 1 and r.stdout == ""
    assert f"{out}: error: cannot write: No such file or directory" in r.stderr
    assert not (tmp_path / "nodir").exists()


# ---------------------------------------------------------------- 3: names at their place

ODD_NAMES = """\
system s: tsk 0
  input `a b`, `c.d` in [0, 10]
    `lo#1` = ramp(10, 0)
    `t t` = ramp(0, 10)
  output `y y` in [0, 10]
  rule 1: if `a b` is `lo#1` and `c.d` is `t t` then `y y` = 5
"""


@pytest.mark.parametrize("fmt", ["fll", "fis", "fcl"])
def test_a_name_the_format_cannot_spell_is_an_error_at_the_name(tmp_path, fmt):
    src = tmp_path / "q.fz"
    src.write_text(ODD_NAMES)
    r = run(export_cmd, str(src), "--to", fmt)
    F = fmt.upper()
    assert r.exit_code == 1 and r.stdout == ""
    assert f"{src}:2:9: error: the variable name 'a b' is not an identifier, which {F} needs" \
        in r.stderr
    assert f"{src}:2:16: error: the variable name 'c.d' is not an identifier" in r.stderr
    assert f"{src}:3:5: error: the term (of 'a b') name 'lo#1' is not an identifier" in r.stderr
    assert f"{src}:4:5: error: the term (of 'c.d') name 't t' is not an identifier" in r.stderr
    assert f"{src}:5:10: error: the variable name 'y y' is not an identifier" in r.stderr


def test_a_reserved_system_name_and_an_odd_block_name_are_at_their_place(tmp_path):
    src = tmp_path / "r.fz"
    src.write_text("system `if`: tsk 0\n  input x in [0, 10]\n    lo = ramp(10, 0)\n"
                   "  output y in [0, 10]\n  block `b c`\n    rule 1: if x is lo then y = 5\n")
    r = run(export_cmd, str(src), "--to", "fcl")
    assert r.exit_code == 1
    assert f"{src}:1:8: error: the system name 'if' is a reserved word in FCL" in r.stderr
    assert f"{src}:5:9: error: the block name 'b c' is not an identifier" in r.stderr
    # FLL's and FIS's engine and block names are free text (no rule names them): a
    # block name read from `RuleBlock: b c` exports again
    r = run(export_cmd, str(src), "--to", "fll")
    assert r.exit_code == 0 and "Engine: if\n" in r.stdout and "RuleBlock: b c\n" in r.stdout
    src.write_text(src.read_text().replace("block `b c`", "block `b#c`"))
    r = run(export_cmd, str(src), "--to", "fll")
    assert r.exit_code == 1
    assert f"{src}:5:9: error: the block name 'b#c' cannot be written in FLL" in r.stderr


# ---------------------------------------------------------------- 4: FIS weights, ImpMethod

FIRST_RULE = "1 1, 1 (1) : 2"


@pytest.mark.parametrize("weight, shown", [("60", "60"), ("1e400", "inf"), ("-0.5", "-0.5")])
def test_a_fis_rule_weight_outside_0_1_is_an_error_at_the_weight(tmp_path, weight, shown):
    rule = FIRST_RULE.replace("(1)", f"({weight})")
    text = TIPPER_FIS.replace(FIRST_RULE, rule)
    src = tmp_path / "w.fis"
    src.write_text(text)
    r = run(import_cmd, str(src))
    line, col = where(text, rule, weight)
    assert r.exit_code == 1 and r.stdout == ""
    assert f"{src}:{line}:{col}: error: a rule weight must be in [0, 1], not {shown}" \
        in r.stderr
    assert "does not check" not in r.stderr and ".fis.fz" not in r.stderr


@pytest.mark.parametrize("rule", [
    "If (service is poor) or (food is rancid) then (tip is cheap) (60)",
    "service==poor | food==rancid => tip=cheap (60)",
])
def test_a_verbose_or_symbolic_fis_rule_weight_is_at_the_weight_too(tmp_path, rule):
    text = TIPPER_FIS.replace(FIRST_RULE, rule)
    src = tmp_path / "w.fis"
    src.write_text(text)
    r = run(import_cmd, str(src))
    line, col = where(text, rule, "60")
    assert r.exit_code == 1
    assert f"{src}:{line}:{col}: error: a rule weight must be in [0, 1], not 60" in r.stderr


def test_an_fll_rule_weight_outside_0_1_is_an_error_at_the_weight(tmp_path):
    text = ("Engine: e\nInputVariable: x\n  range: 0 1\n  term: lo Ramp 1 0\n"
            "OutputVariable: y\n  range: 0 1\n  defuzzifier: WeightedAverage\n"
            "  term: c Constant 1\nRuleBlock:\n  rule: if x is lo then y is c with 60\n")
    src = tmp_path / "w.fll"
    src.write_text(text)
    r = run(import_cmd, str(src))
    assert r.exit_code == 1
    assert f"{src}:10:37: error: a rule weight must be in [0, 1], not 60" in r.stderr
    assert "does not check" not in r.stderr


def test_a_mamdani_fis_without_impmethod_implies_with_min_as_matlab(tmp_path):
    src = tmp_path / "t.fis"
    src.write_text(TIPPER_FIS.replace("ImpMethod='min'\n", ""))
    r = run(import_cmd, str(src))
    assert r.exit_code == 0
    assert "  implication: min\n" in r.stdout
    assert f"{src}:1:1: warning: no ImpMethod: MATLAB's default for a mamfis, 'min'" \
        in r.stderr
    same = tmp_path / "same.fis"
    same.write_text(TIPPER_FIS)
    assert run(import_cmd, str(same)).stdout.replace("same", "t") == r.stdout.replace("same", "t")


@pytest.mark.parametrize("kind", ["mamdani", "sugeno"])
def test_a_fis_without_its_methods_takes_matlabs_defaults(tmp_path, kind):
    """Only a missing ImpMethod took MATLAB's default; a missing AndMethod, OrMethod
    or DefuzzMethod (which MATLAB defaults too) was an error at the rules."""
    text = TIPPER_FIS if kind == "mamdani" else TIPPER_FIS.replace(
        "Type='mamdani'", "Type='sugeno'").replace(
        "ImpMethod='min'\nAggMethod='max'\nDefuzzMethod='centroid'\n", "").replace(
        "'trimf',[0 5 10]", "'constant',[5]").replace(
        "'trimf',[10 15 20]", "'constant',[15]").replace("'trimf',[20 25 30]", "'constant',[25]")
    written = {"mamdani": {"AndMethod": "min", "OrMethod": "max", "ImpMethod": "min",
                           "AggMethod": "max", "DefuzzMethod": "centroid"},
               "sugeno": {"AndMethod": "prod", "OrMethod": "probor", "DefuzzMethod": "wtaver"}}
    bare = text
    for key in written[kind]:
        bare = "\n".join(x for x in bare.split("\n") if not x.startswith(f"{key}="))
    full = bare.replace("[Input1]", "".join(f"{k}='{v}'\n" for k, v in written[kind].items())
                        + "\n[Input1]")
    src, ref = tmp_path / "bare.fis", tmp_path / "full.fis"
    src.write_text(bare)
    ref.write_text(full)
    r = run(import_cmd, str(src))
    assert r.exit_code == 0, r.stderr
    assert f"{src}:1:1: warning: no {', '.join(written[kind])}: MATLAB's defaults" in r.stderr
    assert r.stdout.replace("bare", "x") == run(import_cmd, str(ref)).stdout.replace("full", "x")


# ---------------------------------------------------------------- 5: activation's RULES


def test_activation_rule_counts_export_exactly_up_to_fuzzylites_int(tmp_path):
    def text(n):
        return (f"system s: tsk 0\n  input x in [0, 10]\n    lo = ramp(10, 0)\n"
                f"  output y in [0, 10]\n  block b\n    activation: highest {n}\n"
                f"    rule 1: if x is lo then y = 5\n  block c = mirror b\n"
                f"  block d\n    activation: first 1e3 0.5\n"
                f"    rule: if x is lo then y = 4\n")
    src = tmp_path / "h.fz"
    src.write_text(text(2**31 - 1))
    r = run(export_cmd, str(src), "--to", "fll")
    assert r.exit_code == 0, r.stderr
    assert r.stdout.count("  activation: Highest 2147483647\n") == 2  # b and its mirror c
    assert "  activation: First 1000 0.5\n" in r.stdout
    # beyond it: the checker refuses it at the setting, before any export
    src.write_text(text("99999999999999999999999999"))
    r = run(export_cmd, str(src), "--to", "fll")
    assert r.exit_code == 1 and r.stdout == ""
    assert (f"{src}:6:17: error: activation highest: the number of rules is at most "
            "2147483647") in r.stderr


# ---------------------------------------------------------------- resolution bound

RES_FLL = """\
Engine: e
InputVariable: x
  range: 0 1
  term: lo Triangle 0 0 1
OutputVariable: y
  range: 0 1
  aggregation: Maximum
  defuzzifier: Centroid {res}
  term: a Triangle 0 0 1
RuleBlock:
  conjunction: Minimum
  implication: Minimum
  rule: if x is lo then y is a
"""


def test_an_fll_resolution_beyond_the_fz_bound_is_refused_at_its_line(tmp_path):
    from fzc.check import MAX_RESOLUTION

    src = tmp_path / "res.fll"
    src.write_text(RES_FLL.format(res=MAX_RESOLUTION + 1))
    r = run(import_cmd, str(src))
    assert r.exit_code == 1
    assert f"{src}:8:16: error: the resolution must be at most 1,000,000" in r.stderr
    assert "importer" not in r.stderr
    src.write_text(RES_FLL.format(res=MAX_RESOLUTION))
    r = run(import_cmd, str(src))
    assert r.exit_code == 0 and "resolution: 1000000" in r.stdout


def test_an_imported_activation_count_beyond_fuzzylites_int_is_refused_at_its_line(tmp_path):
    src = tmp_path / "act.fll"
    src.write_text(FLL_ACT.format(n=2**31))
    r = run(import_cmd, str(src))
    assert r.exit_code == 1 and "importer" not in r.stderr
    assert (f"{src}:14:3: error: activation Highest: the number of rules is at most "
            "2147483647") in r.stderr
    src.write_text(FLL_ACT.format(n=2**31 - 1))
    r = run(import_cmd, str(src))
    assert r.exit_code == 0 and "activation: highest 2147483647" in r.stdout


FLL_ACT = """\
Engine: e
InputVariable: x
  range: 0 10
  term: lo Ramp 10 0
OutputVariable: y
  range: 0 10
  defuzzifier: WeightedAverage TakagiSugeno
  term: four Constant 4
RuleBlock:
  conjunction: none
  disjunction: none
  implication: none
  rule: if x is lo then y is four
  activation: Highest {n}
"""
