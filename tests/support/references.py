"""The language's references, written from docs/language.md and not from the implementation: the
property tests hold the translators to them."""
from __future__ import annotations

import math

from thymio_fsm.lang import functions as F


# ---------------------------------------------------------------- the reference, from docs/language.md
def nan_or(f, *args):
    return math.nan if any(a != a for a in args) else f(*args)


ref_wrap = F.TABLE["wrap_angle"].reference  # the table's, written from the definition


def ref_div(a, b):
    if b == 0:
        if a != a or a == 0:
            return math.nan
        return math.copysign(math.inf, a) * math.copysign(1.0, b)
    return a / b


safe = F.total_reference  # f made total: NaN where math raises


# every function's reference is written in its table row, independently of its forms
# (thymio_fsm/lang/functions.py: Function.reference), so a new function is tested where it is added
def ref_func(name):
    return F.TABLE[name].reference


__all__ = ["nan_or", "ref_wrap", "ref_div", "safe", "ref_func"]
