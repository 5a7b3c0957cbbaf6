"""The `fzc` command's entry point: the click group (fzc/cli.py) with Ctrl-C
caught from the first instruction, so that an interrupt while the modules load,
or while click loads a command, prints `fzc: interrupted` and exits 130, as one
during a command does (`cliutil.guarded`), and never a traceback (nor click's
"Aborted!", exit 1)."""

import sys


def _interrupted():
    try:
        sys.stderr.write("fzc: interrupted\n")
        sys.stderr.flush()
    except Exception:  # a closed stderr: the exit status still says it
        pass
    sys.exit(130)


def main(argv=None):
    try:
        import click

        from .cli import main as group

        try:
            rv = group.main(args=argv, prog_name="fzc", standalone_mode=False)
        except click.Abort as e:  # click's own wrapping of Ctrl-C (or of EOF at a prompt)
            if isinstance(e.__cause__, KeyboardInterrupt):
                _interrupted()
            click.echo("Aborted!", err=True)
            sys.exit(1)
        except click.ClickException as e:  # bad usage: click's message, exit 2
            e.show()
            sys.exit(e.exit_code)
        sys.exit(rv if isinstance(rv, int) else 0)  # --help, --version: click's code
    except KeyboardInterrupt:
        _interrupted()
