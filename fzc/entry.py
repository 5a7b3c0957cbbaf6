"""The `fzc` command's entry point: the click group (fzc/cli.py) with Ctrl-C
caught from the first instruction, so that an interrupt while the modules load
prints `fzc: interrupted` and exits 130, as one during a command does, and
never a traceback. (Each command's own handler is `cliutil.guarded`.)"""

import sys


def main(argv=None):
    try:
        from .cli import main as group

        group(args=argv, prog_name="fzc")
    except KeyboardInterrupt:
        try:
            sys.stderr.write("fzc: interrupted\n")
            sys.stderr.flush()
        except Exception:  # a closed stderr: the exit status still says it
            pass
        sys.exit(130)
