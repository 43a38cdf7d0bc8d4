"""The exception tree: every problem a user can cause says where, what, and the way out."""
from __future__ import annotations

import difflib
from dataclasses import dataclass


@dataclass(frozen=True)
class Location:
    """A place in a source document, 1-based like an editor shows it."""

    path: str
    line: int
    col: int

    def __str__(self) -> str:
        return f"{self.path}:{self.line}:{self.col}"


@dataclass(frozen=True)
class Problem:
    """One finding about a document: an error stops loading, a warning does not."""

    loc: Location
    message: str
    severity: str = "error"  # "error" or "warning"

    def __str__(self) -> str:
        tag = "" if self.severity == "error" else "warning: "
        return f"{self.loc}: {tag}{self.message}"


class ThymioFSMError(Exception):
    """Base class of every error this library raises on purpose."""


class DefinitionError(ThymioFSMError, ValueError):
    """A behaviour, track or robot document is invalid.

    ``problems`` holds every error found in the document, so a user fixes them in one pass;
    the message lists them one per line, each starting ``path:line:col:``.
    """

    def __init__(self, problems: list[Problem]):
        if not problems:
            raise UsageError("DefinitionError needs at least one problem")
        self.problems = list(problems)
        super().__init__("\n".join(str(p) for p in self.problems))

    @property
    def first(self) -> Problem:
        return self.problems[0]

    def __reduce__(self):  # survive a trip between processes (stress workers) with problems intact
        return (type(self), (self.problems,))


class UsageError(ThymioFSMError, TypeError, ValueError):
    """An API function or a command was called with arguments of the wrong kind; the message says
    what was given and what it takes."""


class ObservationError(ThymioFSMError, ValueError):
    """An observation handed to ``Controller.step`` is missing a field or holds an impossible value."""

    def __init__(self, field: str, message: str):
        self.field = field
        self.detail = message
        super().__init__(f"observation field {field!r}: {message}")

    def __reduce__(self):
        return (type(self), (self.field, self.detail))


def did_you_mean(word: str, choices, kind: str) -> str:
    """The way-out part of a message: the closest known names, and the full list when it is short."""
    choices = sorted(set(choices))
    close = difflib.get_close_matches(word, choices, n=1, cutoff=0.6)
    hint = f"did you mean {close[0]!r}? " if close else ""
    if not choices:
        return f"{hint}no {kind} are defined"
    listed = ", ".join(choices[:12]) + (", ..." if len(choices) > 12 else "")
    return f"{hint}{kind} are: {listed}"


__all__ = ["Location", "Problem", "ThymioFSMError", "DefinitionError", "UsageError", "ObservationError", "did_you_mean"]
