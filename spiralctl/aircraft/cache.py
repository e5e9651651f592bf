"""A verified on-disk cache of parsed aircraft files (fast start).

Parsing an aircraft file converts every unit with pint, whose import and
registry cost about 0.3 s: more than the rest of ``spiralctl trim``. The
parsed values (SI floats and strings, nothing else) are kept as JSON under
the user's cache folder, keyed by the SHA-256 of the file's text and of the
parser's own source, so that a changed file or a changed parser never hits
a stale entry. Every entry carries the SHA-256 of its payload and is
checked on reading: a damaged, foreign or truncated entry is ignored (and
the file parsed again), never trusted. JSON is only ever read as data.

The folder is the user's private cache folder (:mod:`spiralctl.cache_dir`:
``$SPIRALCTL_CACHE_DIR``, else ``$XDG_CACHE_HOME/spiralctl``, else
``~/.cache/spiralctl``, used only if no one else can write it;
``SPIRALCTL_CACHE_DIR=off`` disables the cache), and an entry is read only
if it is a regular file of the user's that no one else can write: the
digest inside an entry tells damage apart, not an edit by someone who can
write the folder. Writing is best effort: a read-only home only costs the
speed.
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

__all__ = ["cache_dir", "get", "put"]

#: Largest entry read [bytes] (an aircraft has a few kB).
_MAX_BYTES = 1 << 20
_SCHEMA = 1


def cache_dir() -> Path | None:
    """The private cache folder, or None when disabled."""
    from ..cache_dir import cache_root

    return cache_root()


#: The parser and the checks it calls, from the package's folder (read as files:
#: this module is imported by the parser).
PARSER_SOURCES = ("aircraft/aircraft_file.py", "validate.py")


def _parser_digest() -> str:
    h = hashlib.sha256()
    here = Path(__file__).resolve().parent.parent
    for name in PARSER_SOURCES:
        h.update((here / name).read_bytes())
    return h.hexdigest()


def _key(text: str) -> str:
    h = hashlib.sha256()
    h.update(f"spiralctl-aircraft-{_SCHEMA}\0".encode())
    h.update(_parser_digest().encode())
    h.update(b"\0")
    h.update(text.encode("utf-8", "surrogatepass"))
    return h.hexdigest()


def _digest(payload: dict) -> str:
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()


def _valid(payload) -> bool:
    """Only plain numbers, strings and lists of numbers, as an Aircraft has."""
    if not isinstance(payload, dict):
        return False
    for k, v in payload.items():
        if k in ("aero",):
            if not isinstance(v, dict) or not all(
                    isinstance(c, list) and c and all(isinstance(x, (int, float))
                                                      and math.isfinite(x) for x in c)
                    for c in v.values()):
                return False
        elif k == "notes":
            if not isinstance(v, dict) or not all(isinstance(x, str) for x in v.values()):
                return False
        elif k == "drag":  # the speed-free model's drag polynomial, or None
            if v is not None and not (isinstance(v, list) and v and all(
                    isinstance(x, (int, float)) and math.isfinite(x) for x in v)):
                return False
        elif v is None:  # an optional value not given (e.g. max_thrust)
            continue
        elif isinstance(v, float) or (isinstance(v, int) and not isinstance(v, bool)):
            if not (math.isfinite(v) or v == math.inf):  # inf: V_NE not given
                return False
        elif not isinstance(v, str):
            return False
    return True


def get(text: str) -> dict | None:
    """The parsed fields of an aircraft file's `text`, or None (miss or bad entry)."""
    d = cache_dir()
    if d is None:
        return None
    key = _key(text)
    p = d / f"aircraft-{key}.json"
    from ..cache_dir import private_file

    from ..errors import SpiralctlError
    from ..io.read import load_json, read_bytes

    try:
        if not private_file(p):
            return None
        doc = load_json(read_bytes(p, limit=_MAX_BYTES, what="a cache entry", follow=False),
                        what="cache entry", where=p)
    except SpiralctlError:  # missing, not regular, too large, not JSON: a miss
        return None
    if not (isinstance(doc, dict) and doc.get("key") == key):
        return None
    payload = doc.get("aircraft")
    if not _valid(payload) or doc.get("sha256") != _digest(payload):
        return None
    payload["aero"] = {k: tuple(float(x) for x in v) for k, v in payload["aero"].items()}
    if payload.get("drag") is not None:
        payload["drag"] = tuple(float(x) for x in payload["drag"])
    return payload


def put(text: str, fields: dict) -> None:
    """Store the parsed `fields` for `text` (best effort, atomic)."""
    d = cache_dir()
    if d is None:
        return
    payload = {k: (list(v) if isinstance(v, tuple) else v) for k, v in fields.items()}
    payload["aero"] = {k: list(v) for k, v in fields["aero"].items()}
    payload["notes"] = dict(fields["notes"])
    if not _valid(payload):
        return
    key = _key(text)
    doc = {"key": key, "aircraft": payload, "sha256": _digest(payload)}
    from ..io.output import OutputError, write_atomic

    try:
        write_atomic(d / f"aircraft-{key}.json", json.dumps(doc), "cache")
    except OutputError:  # a full disk: the cache is best effort
        pass
