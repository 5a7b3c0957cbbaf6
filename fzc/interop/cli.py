"""`fzc import` and `fzc export`: plain click commands for the main group.

    fzc import FILE.{fll,fis,fcl} [-o OUT.fz] [--from fll|fis|fcl]
    fzc export FILE.fz --to fll|fis|fcl [-o OUT] [--system NAME] [--lossy]

Without `-o` the result goes to standard output. Errors print as
`path:line:col: error: ...` (in the foreign file for import, in the .fz file
for export) and exit 1; warnings go to standard error. An export that would
lose something stops and names each construct; `--lossy` drops them instead,
with one warning each. The lead attaches these to `fzc.cli.main`
(`main.add_command(import_cmd)`, `main.add_command(export_cmd)`).
"""

from __future__ import annotations

from pathlib import Path

import click

from ..cliutil import echo_diags as _echo_diags
from ..cliutil import guarded, refuse_empty, refuse_overwrite, write_atomic
from ..errors import Diagnostic, FzError
from ..parse import decode
from .exports import export_text
from .imports import FORMATS, import_text


def _read_text(path: str) -> str:
    try:
        return decode(Path(path).read_bytes(), path)
    except IsADirectoryError:
        raise FzError(Diagnostic("is a directory, not a file", path))
    except OSError as e:
        raise FzError(Diagnostic(f"cannot read: {e.strerror or e}", path))


def _emit(text: str, output) -> None:
    if output is None or output == "-":
        click.echo(text, nl=False)
    else:
        try:
            write_atomic(Path(output), text)
        except OSError as e:
            raise FzError(Diagnostic(f"cannot write: {e.strerror or e}", str(output)))


@click.command("import")
@click.argument("file", type=click.Path(dir_okay=False))
@click.option("-o", "--output", type=click.Path(dir_okay=False),
              help="Write the .fz text here (default: standard output).")
@click.option("--from", "fmt", type=click.Choice(FORMATS),
              help="The file's format, when its extension does not say.")
@guarded()
def import_cmd(file, output, fmt):
    """Read a FuzzyLite (.fll), MATLAB (.fis) or IEC 61131-7 (.fcl) controller as .fz."""
    refuse_empty(output, "-o")
    refuse_overwrite(output, [file])
    got = import_text(_read_text(file), file, fmt)
    _echo_diags(got.warnings)
    _emit(got.text, output)


@click.command("export")
@click.argument("file", type=click.Path(dir_okay=False))
@click.option("--to", "fmt", type=click.Choice(FORMATS), required=True,
              help="The format to write.")
@click.option("-o", "--output", type=click.Path(dir_okay=False),
              help="Write the result here (default: standard output).")
@click.option("--system", "system_name", help="The system to export, when the file has several.")
@click.option("--lossy", is_flag=True,
              help="Drop what the format cannot carry (a warning each) instead of stopping.")
@guarded()
def export_cmd(file, fmt, output, system_name, lossy):
    """Write a .fz system as FuzzyLite FLL, MATLAB FIS or IEC 61131-7 FCL."""
    refuse_empty(output, "-o")
    refuse_overwrite(output, [file])
    got = export_text(_read_text(file), fmt, file, system=system_name, lossy=lossy)
    _echo_diags(got.warnings)
    _emit(got.text, output)
