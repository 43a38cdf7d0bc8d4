"""Backends: a MachineSpec is lowered once into a tick plan (``plan``); each backend emits it.

``transitions`` (the reference: a real transitions.Machine), ``compiled`` (one generated Python
function) and ``numpy`` (N robots over arrays). ``base.Backend`` is the contract a new backend
implements; ``translate`` the one expression translator; ``codegen`` its scalar callables.
Backends are picked by name through ``thymio_fsm.backend_class``, imported when first asked for.
"""
from .base import Backend
from .plan import TickPlan, lower

__all__ = ["Backend", "TickPlan", "lower"]
