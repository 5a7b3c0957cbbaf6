"""What every command shares: printing diagnostics, turning errors into exit
codes without tracebacks, reading inputs, and writing files atomically."""

from __future__ import annotations

import errno
import functools
import glob
import math
import os
import stat
import sys
import tempfile
import time
from pathlib import Path
from typing import Iterable, List, Union

import click

from .errors import Diagnostic, FzError


def echo_diags(diags, err=True):
    for d in diags:
        click.echo(d.render() if isinstance(d, Diagnostic) else str(d), err=err)


def guarded(code_on_error: int = 1):
    """Turn FzError into its message and exit code; anything else into one line."""

    def deco(f):
        @functools.wraps(f)
        def wrapper(*a, **kw):
            try:
                return f(*a, **kw)
            except FzError as e:
                echo_diags(e.diagnostics)
                sys.exit(code_on_error)
            except click.exceptions.Exit:
                raise
            except (click.ClickException, click.Abort):
                raise
            except KeyboardInterrupt:
                click.echo("fzc: interrupted", err=True)
                sys.exit(130)
            except SystemExit:
                raise
            except RecursionError:
                click.echo("fzc: error: input nests too deeply", err=True)
                if os.environ.get("FZC_DEBUG"):
                    raise
                sys.exit(code_on_error)
            except BrokenPipeError:
                # the reader went away (`fzc sim ... | head`): stop quietly, as a
                # program killed by SIGPIPE does; stdout to /dev/null so that the
                # interpreter's last flush does not fail again
                devnull = os.open(os.devnull, os.O_WRONLY)
                os.dup2(devnull, sys.stdout.fileno())
                sys.exit(141)
            except OSError as e:
                if e.errno not in _WRITE_ERRNOS:
                    _internal(e)
                # the disk (or the terminal's device) took no more: stdout or a file
                # full (`> /dev/full`), its device failing. Not a bug of ours: say
                # so, and point stdout at /dev/null, so that the last flush is quiet
                try:
                    click.echo(f"fzc: error: cannot write: {e.strerror or e}", err=True)
                except Exception:
                    pass
                devnull = os.open(os.devnull, os.O_WRONLY)
                os.dup2(devnull, sys.stdout.fileno())
                sys.exit(code_on_error)
            except Exception as e:  # a bug of ours: say so in one line, no traceback
                _internal(e)

        return wrapper

    return deco


_WRITE_ERRNOS = (errno.ENOSPC, errno.EIO, errno.EDQUOT, errno.EFBIG, errno.EROFS)


def _internal(e: BaseException):
    """A bug of ours: one line, no traceback (FZC_DEBUG=1: the traceback); exit 3."""
    click.echo(f"fzc: internal error: {type(e).__name__}: {e}", err=True)
    if os.environ.get("FZC_DEBUG"):
        raise e
    sys.exit(3)


class FiniteFloatRange(click.FloatRange):
    """click.FloatRange that also refuses nan and inf: a range check alone lets nan
    through, since every comparison with nan is false."""

    def convert(self, value, param, ctx):
        v = super().convert(value, param, ctx)
        if not math.isfinite(v):
            self.fail(f"{v} is not a finite number.", param, ctx)
        return v


def _umask() -> int:
    mask = os.umask(0o022)  # reading it means setting it: put it straight back
    os.umask(mask)
    return mask


Data = Union[str, bytes, Iterable[str]]  # an iterable: text written piece by piece


def write_atomic(path: Path, data: Data) -> None:
    """Write via a temporary file in the same folder and rename over the target:
    readers never see half a file, and an error leaves the old file as it was.
    `data` may be an iterable of str pieces, so that a large text (a long
    episode's JSON) is never whole in memory.

    A symbolic link is written through: the file it points to is replaced (the
    temporary file goes next to it) and the link stays. A path that is not a file
    (a device such as /dev/null or /dev/stdout, a named pipe) is written to as a
    stream: there is no file to replace, and replacing the device would be wrong. An
    OSError names `path`, never the temporary file.

    A name for an open file descriptor (/dev/stdout, /dev/fd/N, /proc/self/fd/N, or a
    link to one) is written into that descriptor at its position, as the shell's
    own output is: with stdout sent to a file, replacing the file would leave the
    shell writing to a deleted one, and `>>` would lose what came before."""
    given = Path(path)
    try:
        fd = _descriptor(given)
        if fd is not None:
            _write_fd(fd, data)
            return
        try:
            mode = os.stat(given).st_mode
        except (FileNotFoundError, NotADirectoryError):
            mode = None
        if mode is not None and not stat.S_ISREG(mode) and not stat.S_ISDIR(mode):
            _write_stream(given, data)
            return
        path = Path(os.path.realpath(given)) if given.is_symlink() else given
        _write_atomic(path, data)
    except OSError as e:
        if e.errno is None:
            raise
        raise OSError(e.errno, e.strerror, str(given)) from None


def _pieces(data: Data) -> Iterable[Union[str, bytes]]:
    return (data,) if isinstance(data, (str, bytes)) else data


def _mode(data: Data) -> dict:
    """open()'s arguments for writing data as given: bytes raw, text as UTF-8 with its
    line ends untouched."""
    return {"mode": "wb"} if isinstance(data, bytes) else {
        "mode": "w", "encoding": "utf-8", "newline": ""}


_FD_NAMES = {"/dev/stdin": 0, "/dev/stdout": 1, "/dev/stderr": 2}


def _descriptor(path: Path):
    """The file descriptor that `path` names, following links hop by hop (the last
    hop of /proc/self/fd/N is a magic link to the file itself), or None."""
    p = os.path.abspath(path)
    for _ in range(40):
        if p in _FD_NAMES:
            return _FD_NAMES[p]
        head, _, tail = p.rpartition("/")
        if tail.isdigit() and head in ("/dev/fd", "/proc/self/fd", f"/proc/{os.getpid()}/fd"):
            return int(tail)
        try:
            nxt = os.readlink(p)
        except OSError:
            return None
        p = os.path.normpath(os.path.join(os.path.dirname(p), nxt))
    return None


def _write_fd(fd: int, data: Data) -> None:
    for stream in (sys.stdout, sys.stderr):
        try:
            if stream is not None and stream.fileno() == fd:
                stream.flush()  # what was printed before comes first
        except (AttributeError, OSError, ValueError):
            pass
    for piece in _pieces(data):
        view = memoryview(piece if isinstance(piece, bytes) else piece.encode("utf-8"))
        while view:
            view = view[os.write(fd, view):]


def _write_stream(path: Path, data: Data) -> None:
    with open(path, **_mode(data)) as fh:
        for piece in _pieces(data):
            fh.write(piece)


def same_file(a, b) -> bool:
    """Whether paths a and b name one file (links followed)."""
    try:
        return os.path.samefile(a, b)
    except OSError:
        pass
    try:
        return Path(a).resolve() == Path(b).resolve()
    except OSError:
        return False


def refuse_empty(path, option: str) -> None:
    """An FzError when a path option was given as '' (`-o ''`): it names no file, and
    taking it for "not given" would write elsewhere, or nothing, without a word."""
    if path is not None and str(path) == "":
        raise FzError(f"{option} '': an empty path names no file or folder")


def refuse_overwrite(output, inputs, option: str = "-o") -> None:
    """An FzError when writing `output` would overwrite one of `inputs` (say, `fzc
    compile -o a.fz a.fz`, which would replace the rule file by its kernel)."""
    if output is None or str(output) == "-":
        return
    for f in inputs:
        if f is not None and str(f) != "-" and same_file(output, f):
            raise FzError(Diagnostic(f"{option} would overwrite the input file {f}",
                                     str(output)))


def check_writes(writes, inputs) -> None:
    """Before any work: an FzError when a file a command will write would replace
    one it reads, or another it writes, or cannot be written where it is named.
    `writes` is [(option, path)] (path None: not written; "-": standard output),
    `inputs` the paths it reads. Each folder is made as the command would make it,
    and a file is created and removed in it, so that a run of an hour does not end
    in "cannot write" (`fzc tune --out /proc/x.fz`)."""
    named = [(o, p) for o, p in writes if p is not None and str(p) != "-"]
    for k, (option, path) in enumerate(named):
        refuse_overwrite(path, inputs, option)
        for other, p2 in named[:k]:
            if same_file(path, p2):
                raise FzError(Diagnostic(f"{other} and {option} name the same file", str(path)))
        probe_writable(path, option)


def probe_writable(path, option: str) -> None:
    """Make `path`'s folder (as writing it would) and check a file can be made there."""
    p = Path(path)
    if p.is_dir():
        raise FzError(Diagnostic(f"{option} names a folder, not a file", str(p)))
    parent = p.parent
    for up in [parent, *parent.parents]:  # `--out base.toml/o.fz`: say what is in the way
        if up.exists():
            if not up.is_dir():
                raise FzError(Diagnostic(f"{option}: {up} is a file, not a folder", str(p)))
            break
    try:
        parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".probe", dir=str(parent))
        os.close(fd)
        os.unlink(tmp)
    except OSError as e:
        raise FzError(Diagnostic(f"{option}: cannot write here: {e.strerror or e}", str(p)))


def _writer_tag() -> str:
    """This process's mark in its temporary files' names: a hash of the host's name
    (not the name itself) and the process id, so a later write can tell a dead
    writer's file from a live one's."""
    import hashlib
    import socket

    host = hashlib.sha1(socket.gethostname().encode("utf-8", "replace")).hexdigest()[:6]
    return f"{host}-{os.getpid()}"


def _write_atomic(path: Path, data: Data) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.{_writer_tag()}.", suffix=".tmp",
                               dir=str(path.parent) or ".")
    try:
        with os.fdopen(fd, **_mode(data)) as fh:
            for piece in _pieces(data):
                fh.write(piece)
            fh.flush()
            os.fsync(fh.fileno())
        try:  # the old file's mode, else what open() would give a new file
            os.chmod(tmp, os.stat(path).st_mode & 0o7777)
        except FileNotFoundError:
            os.chmod(tmp, 0o666 & ~_umask())
        except OSError:
            pass
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    _sweep_stale(path)


STALE_S = 600  # a temporary file is live for one write: one this old was left by a kill


def _sweep_stale(path: Path) -> None:
    """Remove the temporary files of earlier writes of `path` that a SIGKILL left
    behind (`.NAME.TAG.xxxxxxxx.tmp`): a run killed while writing its checkpoint leaves
    one, and resuming it writes the same file again. One is removed when its writer,
    a process of this host (`_writer_tag`), is gone, or else when it is older than
    STALE_S (a writer elsewhere, or a file of an older fzc)."""
    cutoff = time.time() - STALE_S
    host = _writer_tag().split("-")[0]
    try:
        for old in path.parent.glob(f".{glob.escape(path.name)}.*.tmp"):
            try:
                if old.is_file() and (_writer_gone(old.name[len(path.name) + 2:], host)
                                      or old.stat().st_mtime < cutoff):
                    old.unlink()
            except OSError:
                pass
    except OSError:
        pass


def _writer_gone(rest: str, host: str) -> bool:
    """Whether `rest` (a temporary file's name after `.NAME.`) names a writer on this
    host whose process has ended (POSIX only: elsewhere its age decides)."""
    tag = rest.split(".")[0]
    h, _, pid = tag.partition("-")
    if os.name != "posix" or h != host or not pid.isdigit():
        return False
    if int(pid) == os.getpid():
        return False  # this process writes one file at a time: not a write in progress
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return True
    except (OSError, OverflowError):
        return False  # alive (another user's), or not a pid at all
    return False


def read_text(path: str) -> str:
    """A file's text (UTF-8, a byte-order mark dropped), `-` standard input's (decoded
    the same way, named <stdin>), or an FzError."""
    from .parse import decode

    if path == "-":
        return decode(sys.stdin.buffer.read(), "<stdin>")
    try:
        data = Path(path).read_bytes()
    except IsADirectoryError:
        raise FzError(Diagnostic("is a directory, not a file", path))
    except OSError as e:
        raise FzError(Diagnostic(f"cannot read: {e.strerror or e}", path))
    return decode(data, path)


def expand_paths(paths) -> List[str]:
    """Files as given; a folder stands for the .fz files under it (sorted)."""
    out: List[str] = []
    for p in paths:
        if p != "-" and Path(p).is_dir():
            found = sorted(str(x) for x in Path(p).rglob("*.fz"))
            if not found:
                raise FzError(Diagnostic("no .fz files in this folder", p))
            out += found
        else:
            out.append(p)
    return out
