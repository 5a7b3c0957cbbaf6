"""The `fzc` command line (click). Every error prints as `path:line:col: error:`
and exits non-zero; no input produces a Python traceback."""

from __future__ import annotations

import csv
import io
import math
import sys
from pathlib import Path

import click

from . import __version__
from .cliutil import echo_diags as _echo_diags
from .cliutil import expand_paths, guarded, refuse_empty, refuse_overwrite, write_atomic
from .cliutil import read_text as _read_text
from .errors import Diagnostic, FzError


class _LazyGroup(click.Group):
    """Commands of the later pipeline stages (sim, plot, import, export, tune, lint, repro) are
    imported only when used, so `fzc check` does not pay for numba and matplotlib."""

    lazy = {
        "sim": "fzc.sim.cli:sim",
        "plot": "fzc.sim.cli:plot",
        "import": "fzc.interop.cli:import_cmd",
        "export": "fzc.interop.cli:export_cmd",
        "tune": "fzc.tune.cli:tune",
        "lint": "fzc.tune.lint:lint",
        "repro": "fzc.repro.cli:repro",
    }

    def list_commands(self, ctx):
        return sorted(set(super().list_commands(ctx)) | set(self.lazy))

    def get_command(self, ctx, name):
        if name in self.lazy and name not in self.commands:
            import importlib

            mod, attr = self.lazy[name].split(":")
            self.add_command(getattr(importlib.import_module(mod), attr), name)
        return super().get_command(ctx, name)


def _load(path: str):
    """A rule file, or `-`: standard input (named <stdin> in messages)."""
    from .module import load, load_text

    return load_text(_read_text("-"), "<stdin>") if path == "-" else load(path)


def _one_stdin(command: str, files) -> None:
    if list(files).count("-") > 1:
        raise FzError(f"fzc {command}: '-' (standard input) given more than once")


def _count(n: int, word: str) -> str:
    return f"{n} {word}{'s' * (n != 1)}"


@click.group(cls=_LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="fzc")
def main():
    """fzc: fuzzy rule files (.fz) checked, formatted, compared, evaluated and compiled."""


# ---------------------------------------------------------------- check


@main.command()
@click.argument("files", nargs=-1, required=True, type=click.Path())
@click.option("-q", "--quiet", is_flag=True, help="Print only problems.")
@guarded(1)
def check(files, quiet):
    """Check FILES for errors and warnings (exit 1 if any file has an error); `-` reads
    standard input."""
    _one_stdin("check", files)
    bad = 0
    for f in expand_paths(files):
        try:
            m = _load(f)
        except FzError as e:
            _echo_diags(e.diagnostics)
            bad += 1
            continue
        _echo_diags(m.warnings)
        if not quiet:
            n = len(m.systems)
            click.echo(f"{m.path}: ok ({n} system{'s' if n != 1 else ''})")
    sys.exit(1 if bad else 0)


# ---------------------------------------------------------------- fmt


@main.command()
@click.argument("files", nargs=-1, required=True, type=click.Path())
@click.option("--check", "check_only", is_flag=True,
              help="Change nothing; exit 1 if any file is not formatted.")
@guarded(1)
def fmt(files, check_only):
    """Rewrite FILES in canonical layout (comments kept). `-` formats stdin to stdout."""
    from .format import format_text

    changed, bad = [], 0
    if list(files).count("-") > 1:
        raise FzError("fzc fmt: '-' (standard input) given more than once")
    for f in expand_paths(files):
        try:
            if f == "-":  # to stdout; with --check nothing is written, the exit status says
                text = _read_text("-")
                new = format_text(text, "<stdin>")
                if not check_only:
                    click.echo(new, nl=False)
                elif new != text:
                    changed.append(f)
                    click.echo("would reformat <stdin>", err=True)
                continue
            text = _read_text(f)
            new = format_text(text, f)
        except FzError as e:
            _echo_diags(e.diagnostics)
            bad += 1
            continue
        if new != text:
            changed.append(f)
            if check_only:
                click.echo(f"would reformat {f}", err=True)
            else:
                try:
                    write_atomic(Path(f), new)
                except OSError as e:
                    _echo_diags([Diagnostic(f"cannot write: {e.strerror or e}", f)])
                    bad += 1
                    continue
                click.echo(f"reformatted {f}", err=True)
    if bad:
        sys.exit(1)
    if check_only and changed:
        sys.exit(1)


# ---------------------------------------------------------------- diff


@main.command()
@click.argument("args", nargs=-1, required=True)
@click.option("--git", "git_mode", is_flag=True,
              help="Called by git as an external diff driver (7 arguments).")
def diff(args, git_mode):
    """Compare two rule files by meaning: exit 0 same, 1 different, 2 error.

    As a git diff driver: `git config diff.fz.command "fzc diff --git"` and
    `*.fz diff=fz` in .gitattributes.
    """
    try:
        from .diff_output import git_driver, main_diff

        if git_mode:
            if len(args) not in (1, 7, 9):  # what git passes; anything else is a person
                raise FzError(
                    f"fzc diff --git takes the 1, 7 or 9 arguments git passes a diff "
                    f"driver, got {len(args)}; to compare two files: fzc diff OLD NEW")
            click.echo(git_driver(list(args)), nl=False)
            sys.exit(0)
        if len(args) != 2:
            raise FzError(f"fzc diff takes two files, got {len(args)}")
        text, code = main_diff(args[0], args[1])
    except FzError as e:
        _echo_diags(e.diagnostics)
        sys.exit(2)
    except SystemExit:
        raise
    except Exception as e:
        click.echo(f"fzc: internal error: {type(e).__name__}: {e}", err=True)
        sys.exit(2)
    if text:
        click.echo(text, nl=not text.endswith("\n"))
    sys.exit(code)


# ---------------------------------------------------------------- eval


def _fmt_out(value: float, classes) -> str:
    from .numbers import format_number

    if classes and not math.isnan(value) and float(value).is_integer() and 0 <= value < len(classes):
        return classes[int(value)]
    return format_number(value)


@main.command(name="eval")
@click.argument("file", type=click.Path())
@click.option("-s", "--system", "system_name", help="System to run (needed when FILE has several).")
@click.option("-i", "--input", "input_path", type=click.Path(), default="-",
              help="CSV with a header of input names (default: stdin).")
@guarded(1)
def eval_(file, system_name, input_path):
    """Evaluate a system on CSV rows: input names in the header, outputs as CSV.
    `-` as FILE reads the rule file from standard input (the CSV then needs --input)."""
    import numpy as np

    refuse_empty(input_path, "--input")
    if file == "-" and input_path == "-":
        raise FzError("fzc eval: the rule file and the CSV cannot both be standard input "
                      "('-'): give the CSV with --input FILE")
    m = _load(file)
    sysobj = m.system(system_name)
    k = m.compile(sysobj.name)
    src = "<stdin>" if input_path == "-" else input_path
    text = _read_text(input_path)
    # line numbers from the reader (line_num: the lines read so far), not the record
    # count: a quoted field may span lines
    reader = csv.reader(io.StringIO(text))
    try:
        header = next(reader, None)
        if header is None:
            raise FzError(Diagnostic("no CSV header: expected a line of input names", src, 1))
        header = [h.strip() for h in header]
        twice = sorted({h for h in header if h and header.count(h) > 1})
        if twice:
            raise FzError(Diagnostic(f"the CSV header names column(s) {', '.join(twice)} more "
                                     "than once", src, 1))
        missing = [n for n in k.inputs if n not in header]
        if missing:
            raise FzError(Diagnostic(f"the CSV header lacks input(s) {', '.join(missing)} "
                                     f"(system {sysobj.name} reads {', '.join(k.inputs)})",
                                     src, 1))
        cols = [header.index(n) for n in k.inputs]
        X = []
        ln = reader.line_num + 1  # the line the next record starts on
        for row in reader:
            start, ln = ln, reader.line_num + 1
            if not row or all(not c.strip() for c in row):
                continue
            if len(row) != len(header):
                raise FzError(Diagnostic(f"row has {_count(len(row), 'field')}, header has "
                                         f"{len(header)}", src, start))
            vals = []
            for c in cols:
                cell = row[c].strip()
                try:
                    # float() reads '1_0' as 10 and any script's digits ('١' as 1): a CSV
                    # number is ASCII without underscores
                    if "_" in cell or not cell.isascii():
                        raise ValueError(cell)
                    vals.append(float(cell))
                except ValueError:
                    raise FzError(Diagnostic(f"'{cell}' in column {header[c]} is not a number",
                                             src, start))
            X.append(vals)
    except csv.Error as e:
        raise FzError(Diagnostic(f"bad CSV: {e}", src, reader.line_num or 1))
    Y = k.batch(np.array(X, dtype=float).reshape(len(X), len(k.inputs)))
    classes = {o.name: o.classes for o in sysobj.outputs}
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(k.outputs)
    for y in Y:
        w.writerow([_fmt_out(v, classes.get(n)) for n, v in zip(k.outputs, y)])
    click.echo(out.getvalue(), nl=False)


# ---------------------------------------------------------------- test


@main.command(name="test")
@click.argument("files", nargs=-1, required=True, type=click.Path())
@click.option("-v", "--verbose", is_flag=True, help="Also list the expectations that pass.")
@guarded(1)
def test_(files, verbose):
    """Run the `expect` lines of FILES; exit 1 if any fails."""
    from .expect import run_expects

    _one_stdin("test", files)
    passed = failed = 0
    for f in expand_paths(files):
        try:
            m = _load(f)
        except FzError as e:
            _echo_diags(e.diagnostics)
            failed += 1
            continue
        for res in run_expects(m):
            if res.ok:
                passed += 1
                if verbose:
                    click.echo(f"{res.where}: ok: {res.text}")
            else:
                failed += 1
                click.echo(res.diagnostic.render(), err=True)
    click.echo(f"{passed} passed, {failed} failed")
    sys.exit(1 if failed else 0)


# ---------------------------------------------------------------- compile


@main.command(name="compile")
@click.argument("files", nargs=-1, required=True, type=click.Path())
@click.option("-s", "--system", "system_name", help="Only this system (of a single FILE).")
@click.option("-o", "--output", type=click.Path(dir_okay=False),
              help="Write a standalone kernel module (needs only numpy and numba) with the "
                   "current parameter values as defaults (-: to standard output).")
@click.option("--emit-source", is_flag=True, help="Print the generated kernel source.")
@click.option("--dtype", type=click.Choice(["float64", "float32"]), default="float64",
              show_default=True, help="Float type of the kernels.")
@guarded(1)
def compile_(files, system_name, output, emit_source, dtype):
    """Check FILES, compile their systems and print a summary of each.

    With -o or --emit-source: one FILE and one system (--system when FILE has
    several); the summary then goes to stderr. `-` reads standard input.
    """
    from .summary import summarize

    refuse_empty(output, "-o")
    if system_name and len(files) > 1:
        raise FzError("--system needs a single FILE")
    if output == "-" and emit_source:
        raise FzError("-o - and --emit-source both write to standard output: give one, or "
                      "-o FILE")
    if output is not None or emit_source:
        from .compile import kernel_source
        from .compile.export import export_source

        paths = expand_paths(files)
        if len(paths) != 1:
            raise FzError(f"-o and --emit-source take one FILE, not {len(paths)}")
        refuse_overwrite(output, paths)
        m = _load(paths[0])
        _echo_diags(m.warnings)
        s = m.system(system_name)
        if emit_source:
            click.echo(kernel_source(s, dtype, file_lines=True), nl=False)
        if output == "-":  # a text like any other: `-` is standard output
            click.echo(export_source(m, s, dtype), nl=False)
        elif output:
            try:
                write_atomic(Path(output), export_source(m, s, dtype))
            except OSError as e:
                raise FzError(Diagnostic(f"cannot write: {e.strerror or e}", output))
        click.echo(f"{paths[0]}: {summarize(m, s)}"
                   + (f" -> {output}" if output and output != "-" else ""), err=True)
        return
    _one_stdin("compile", files)
    bad = 0
    for f in expand_paths(files):
        try:
            m = _load(f)
            _echo_diags(m.warnings)
            systems = [m.system(system_name)] if system_name else list(m.systems)
            if not systems:
                click.echo(f"{m.path}: no system to compile")
            for s in systems:
                m.compile(s.name, dtype=dtype).warm()
                click.echo(f"{m.path}: {summarize(m, s)}")
        except FzError as e:
            _echo_diags(e.diagnostics)
            bad += 1
    sys.exit(1 if bad else 0)



if __name__ == "__main__":  # pragma: no cover
    main()
