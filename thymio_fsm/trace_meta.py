"""What a trace was recorded with, in a sidecar beside it: ``run.csv`` -> ``run.csv.json``.

A trace's rows say what the controller saw and did, not where: without its track, a replay page
drew the default square under a rectangle's path. ``thymio-fsm run --trace`` writes the sidecar;
``replay`` and ``compare`` read it (the track to draw, the overrides the run had). The CSV stays a
plain CSV that any tool reads. The sidecar is untrusted input like the trace: bounded, typed, and
a bad one is an error at its path.
"""
from __future__ import annotations

import json
import os

from .errors import DefinitionError, Location, Problem
from .inputs import read_json

FORMAT, VERSION = "thymio-fsm trace", 1
MAX_BYTES = 64 * 1024
# field -> the JSON types it may have (None: may be null)
FIELDS = {"machine": (str,), "machine_name": (str,), "track": (str,), "robot": (str,), "overrides": (dict,),
          "seed": (int,), "start": (list,), "sim": (str,), "laps": (int, type(None)), "max_time": (int, float),
          "config": (dict,)}


def meta_path(trace_path: str) -> str:
    return f"{trace_path}.json"


def write_meta(path: str, **fields) -> None:
    """Write the sidecar of the trace whose sidecar path is ``path`` (see meta_path)."""
    unknown = set(fields) - set(FIELDS)
    if unknown:  # pragma: no cover - a programming error, not input
        raise TypeError(f"unknown trace meta fields {sorted(unknown)}")
    with open(path, "w", encoding="utf-8") as fh:
        json.dump({"format": FORMAT, "version": VERSION, **fields}, fh, indent=1)


def read_meta(trace_path: str) -> dict | None:
    """The sidecar's fields, or None when the trace has none (a robot's log, an older trace)."""
    path = meta_path(trace_path)
    if not os.path.exists(path):
        return None

    def fail(message):
        raise DefinitionError([Problem(Location(path, 1, 1), message + " (delete it, or run again with --trace)")])
    meta = read_json(path, fail, MAX_BYTES, unreadable="the trace's sidecar {why}",
                     too_big="the trace's sidecar is over {limit} KiB; thymio-fsm writes a few hundred bytes",
                     not_json="the trace's sidecar is not JSON: {error}")
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        fail(f"not a trace's sidecar: expected an object with \"format\": \"{FORMAT}\"")
    if meta.get("version") != VERSION:
        fail(f"sidecar version {meta.get('version')!r}; this thymio-fsm reads version {VERSION}")
    for key, kinds in FIELDS.items():
        if key in meta and (not isinstance(meta[key], kinds) or isinstance(meta[key], bool)):
            fail(f"field {key!r} is a {type(meta[key]).__name__}, expected {' or '.join(k.__name__ for k in kinds)}")
    for k, v in (meta.get("overrides") or {}).items():
        if not isinstance(v, (str, int, float)) or isinstance(v, bool):
            fail(f"override {k!r} is a {type(v).__name__}; an override is a number or a string like '0.1 m/s'")
    return meta


def describe(meta: dict) -> str:
    """One line: what the trace was recorded with."""
    sets = ", ".join(f"{k}={v}" for k, v in (meta.get("overrides") or {}).items())
    return (f"recorded with machine {meta.get('machine_name', '?')} ({meta.get('machine', '?')}) on track "
            f"{meta.get('track', '?')}, robot {meta.get('robot', '?')}, seed {meta.get('seed', '?')}"
            + (f", sim {meta['sim']}" if meta.get("sim", "kinematic") != "kinematic" else "")
            + (f", overrides {sets}" if sets else ""))


__all__ = ["MAX_BYTES", "FIELDS", "meta_path", "write_meta", "read_meta", "describe"]
