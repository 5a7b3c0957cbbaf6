"""Checkpoints: the whole state of a tuning run, as one JSON file written
atomically after every iteration.

The state is a tree of dicts, lists, tuples, str, bool, int, float (inf and
NaN included), None, numpy arrays and numpy scalars (an algorithm's
`state_dict`, the generator's `bit_generator.state` among it). Arrays and
numpy scalars are stored as their dtype, shape and raw bytes (base64), so
loading gives back the exact bits; tuples stay tuples. JSON, not pickle: a
checkpoint is data, and loading one runs no code.

    {"format": "fzc-tune-checkpoint", "version": 1, "fingerprint": "...",
     "state": {...}}

`fingerprint` is the run's identity (see fzc/tune/run.py): `load` refuses a
checkpoint whose fingerprint differs from the run's.
"""

from __future__ import annotations

import base64
import json
from pathlib import Path
from typing import Any, Callable, List, Optional

import numpy as np

from ..errors import Diagnostic, FzError

FORMAT = "fzc-tune-checkpoint"
VERSION = 1


def encode(x: Any) -> Any:
    """The state as JSON-able values (tagged where JSON has no type of its own)."""
    if isinstance(x, np.ndarray):
        a = np.ascontiguousarray(x)
        if a.dtype.hasobject:
            raise TypeError("object arrays cannot be checkpointed")
        return {"__ndarray__": a.dtype.str, "shape": list(a.shape),
                "data": base64.b64encode(a.tobytes()).decode("ascii")}
    if isinstance(x, np.generic):
        a = np.asarray(x)
        return {"__npscalar__": a.dtype.str,
                "data": base64.b64encode(a.tobytes()).decode("ascii")}
    if isinstance(x, bool) or x is None or isinstance(x, (int, str)):
        return x
    if isinstance(x, float):
        return x
    if isinstance(x, tuple):
        return {"__tuple__": [encode(v) for v in x]}
    if isinstance(x, list):
        return [encode(v) for v in x]
    if isinstance(x, dict):
        for k in x:
            if not isinstance(k, str):
                raise TypeError(f"checkpoint dict keys must be str, got {type(k).__name__}")
        if any(k.startswith("__") and k.endswith("__") for k in x):
            return {"__dict__": {k: encode(v) for k, v in x.items()}}
        return {k: encode(v) for k, v in x.items()}
    raise TypeError(f"cannot checkpoint a {type(x).__name__}")


def decode(x: Any) -> Any:
    if isinstance(x, list):
        return [decode(v) for v in x]
    if isinstance(x, dict):
        if "__ndarray__" in x:
            shape = x["shape"]
            if not isinstance(shape, list) or not all(
                    isinstance(k, int) and not isinstance(k, bool) and k >= 0 for k in shape):
                raise ValueError(f"an array's shape is a list of sizes >= 0, not {shape!r}")
            raw = base64.b64decode(x["data"])
            return np.frombuffer(raw, dtype=np.dtype(x["__ndarray__"])).reshape(shape).copy()
        if "__npscalar__" in x:
            raw = base64.b64decode(x["data"])
            return np.frombuffer(raw, dtype=np.dtype(x["__npscalar__"]))[0]
        if "__tuple__" in x:
            return tuple(decode(v) for v in x["__tuple__"])
        if "__dict__" in x:
            return {k: decode(v) for k, v in x["__dict__"].items()}
        return {k: decode(v) for k, v in x.items()}
    return x


def dumps(fingerprint: str, state: dict, parts: Optional[dict] = None) -> str:
    doc = {"format": FORMAT, "version": VERSION, "fingerprint": fingerprint,
           "state": encode(state)}
    if parts is not None:  # what the fingerprint is made of, to say what differs
        doc["parts"] = parts
    return json.dumps(doc, separators=(",", ":")) + "\n"


def save(path, fingerprint: str, state: dict, parts: Optional[dict] = None) -> None:
    """Write atomically: a reader (or a resume after SIGKILL) sees the old file or
    the new one, never half of one. parts: plain JSON beside the fingerprint (the
    inputs it hashes, part by part), for `load`'s `explain`."""
    from ..cliutil import write_atomic

    text = dumps(fingerprint, state, parts)
    try:
        write_atomic(Path(path), text)
    except OSError as e:
        raise FzError(Diagnostic(f"cannot write the checkpoint: {e.strerror or e}", str(path)))


def load(path, fingerprint: str,
         explain: Optional[Callable[[object], List[str]]] = None) -> dict:
    """The state saved at `path`, if it belongs to the run with this fingerprint.
    explain(saved parts or None) -> what differs, said in the refusal (empty: the
    generic list of what the fingerprint holds)."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise FzError(Diagnostic("no checkpoint to resume from (run without --resume first)",
                                 str(path)))
    except (OSError, UnicodeDecodeError) as e:
        raise FzError(Diagnostic(f"cannot read the checkpoint: {getattr(e, 'strerror', e) or e}",
                                 str(path)))
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as e:
        raise FzError(Diagnostic(f"not a checkpoint (bad JSON: {e.msg})", str(path), e.lineno))
    except RecursionError:
        raise FzError(Diagnostic("not a checkpoint (its JSON nests too deeply)", str(path)))
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise FzError(Diagnostic("not an fzc tune checkpoint", str(path)))
    if doc.get("version") != VERSION:
        raise FzError(Diagnostic(f"checkpoint version {doc.get('version')!r}; this fzc reads "
                                 f"version {VERSION}", str(path)))
    if doc.get("fingerprint") != fingerprint:
        why = explain(doc.get("parts")) if explain is not None else []
        raise FzError(Diagnostic(
            "this checkpoint belongs to a different run"
            + (": " + "; ".join(why) if why else
               " (rule files, worlds, aggregate, phase, system, episode options, algorithm, "
               "population or seed differ)"), str(path),
            hint="resume with the same arguments as the run that wrote it, or start afresh "
                 "without --resume"))
    if "state" not in doc:
        raise FzError(Diagnostic("damaged checkpoint: no 'state'", str(path)))
    try:
        return decode(doc["state"])
    except KeyError as e:
        raise FzError(Diagnostic(f"damaged checkpoint: no {e}", str(path)))
    except (TypeError, ValueError, RecursionError) as e:
        what = "it nests too deeply" if isinstance(e, RecursionError) else e
        raise FzError(Diagnostic(f"damaged checkpoint: {what}", str(path)))
