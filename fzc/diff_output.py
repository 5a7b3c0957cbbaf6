"""Changes as text for people: `fzc diff A B`, and git's external diff driver."""

from __future__ import annotations

import difflib
from typing import Dict, Iterable, List, Sequence, Tuple

from . import ir
from .diff import Change, diff_files
from .errors import Diagnostic, FzError
from .format import format_name as _name


def _line(c: Change, retuned: Sequence[Change] = ()) -> List[str]:
    """One change as indented text lines.

    retuned: for a renamed term, the changes of its parameters, said on the
    same line (`renamed term D1.r1 -> D1.near, center 50 -> 61.2`).
    """
    head = f"{c.action} {c.kind} {c.what}"
    if c.action == "renamed":
        nums = "".join(f", {p.what[len(c.new) + 1:]} {p.old} -> {p.new}" for p in retuned)
        return [f"  renamed {c.kind} {c.old} -> {c.new}{nums}"]
    if c.action == "merged":
        return [f"  merged {c.kind} {c.old} into {c.new}"]
    if c.action == "moved":  # a tune line: old is its old place, new its text
        return [f"  moved {c.kind} {c.old} -> {c.what}: {c.new}"]
    if c.action == "added":
        return [f"  {head}: {c.new}"]
    if c.action == "removed":
        return [f"  {head}: {c.old}"]
    if c.kind == "rule" or len(c.old or "") + len(c.new or "") > 60:
        return [f"  {head}:", f"      - {c.old}", f"      + {c.new}"]
    return [f"  {head}: {c.old} -> {c.new}"]


def _retunes(p: Change, term: str) -> bool:
    """Whether p changes one parameter of `term` (OWNER.TERM): `OWNER.TERM.center`."""
    return (p.kind == "parameter" and p.action == "changed" and p.what.startswith(term + ".")
            and "." not in p.what[len(term) + 1:])


def render_changes(changes: Iterable[Change]) -> str:
    """The changes grouped per system (in order of first appearance)."""
    groups: Dict[str, List[Change]] = {}
    for c in changes:
        groups.setdefault(c.system, []).append(c)
    lines = []
    for name, cs in groups.items():
        lines.append(f"system {_name(name)}:")
        k = 0
        while k < len(cs):
            c, k = cs[k], k + 1
            retuned = []
            if c.kind == "term" and c.action == "renamed":
                while k < len(cs) and _retunes(cs[k], c.new):
                    retuned.append(cs[k])
                    k += 1
            lines += _line(c, retuned)
    return "\n".join(lines) if lines else "(no semantic change)"


def render(changes: Sequence[Change], a_path: str, b_path: str) -> str:
    """Human text: the two paths, then the changes grouped per system."""
    return f"--- {a_path}\n+++ {b_path}\n{render_changes(changes)}\n"


def _load(path: str, label: str) -> ir.File:
    """Parse a file (raises FzError); errors name it by `label`."""
    from .parse import decode, parse
    if path == "/dev/null":
        return ir.File(())
    if path == "-":  # standard input
        import sys

        return parse(decode(sys.stdin.buffer.read(), "<stdin>"), "<stdin>")
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as e:
        raise FzError(Diagnostic(f"cannot read: {e.strerror or e}", path=label))
    return parse(decode(data, label), label)


def main_diff(a_path: str, b_path: str) -> Tuple[str, int]:
    """For `fzc diff A B`: (text, exit code 0 same meaning / 1 differs / 2 error)."""
    try:
        if a_path == b_path == "-":
            raise FzError("fzc diff: '-' (standard input) given for both files")
        fa, fb = _load(a_path, a_path), _load(b_path, b_path)
    except FzError as e:
        return e.render() + "\n", 2
    changes = diff_files(fa, fb)
    return render(changes, a_path, b_path), 1 if changes else 0


def _text_diff(old_file: str, new_file: str, a: str, b: str) -> str:
    """The hunks of a plain unified diff: the fallback when a side does not parse."""
    def lines(p):
        if p == "/dev/null":
            return []
        try:
            with open(p, "rb") as f:
                return f.read().decode("utf-8", "replace").splitlines(keepends=True)
        except OSError:
            return []
    out = list(difflib.unified_diff(lines(old_file), lines(new_file), a, b))[2:]  # no ---/+++
    return "".join(x if x.endswith("\n") else x + "\n" for x in out)


def git_driver(argv: List[str]) -> str:
    """Git's external diff: `path old-file old-hex old-mode new-file new-hex new-mode`.

    Git adds `new-path rename-info` for a rename and passes only `path` for an
    unmerged file. A missing side is /dev/null (all added or all removed). A
    side that does not parse is named with its first error and the text diff
    follows. Never raises: git stops on a failing diff command.
    """
    try:
        if len(argv) < 7:
            path = argv[0] if argv else "?"
            return f"diff --fz a/{path} b/{path}\n* Unmerged path {path}\n"
        path, old_file, new_file = argv[0], argv[1], argv[4]
        new_path = argv[7] if len(argv) >= 9 else path
        a = "/dev/null" if old_file == "/dev/null" else f"a/{path}"
        b = "/dev/null" if new_file == "/dev/null" else f"b/{new_path}"
        head = f"diff --fz a/{path} b/{new_path}\n--- {a}\n+++ {b}\n"
        files, errors = [], []
        for f, label in ((old_file, a), (new_file, b)):
            try:
                files.append(_load(f, label))
            except FzError as e:
                first = e.render().splitlines()[0] if e.render() else "error"
                if first.startswith(label + ":"):
                    first = first[len(label) + 1:].lstrip()
                errors.append(f"{label}: cannot parse: {first}")
        if errors:
            return head + "\n".join(errors) + "\n" + _text_diff(old_file, new_file, a, b)
        return head + render_changes(diff_files(*files)) + "\n"
    except Exception as e:  # a bug here must not stop `git diff`
        return f"diff --fz: internal error: {type(e).__name__}: {e}\n"
