"""Backends: a MachineSpec is lowered once into a tick plan (``plan``); each backend emits it.

``transitions`` (the reference: a real transitions.Machine), ``compiled`` (one generated Python
function) and ``numpy`` (N robots over arrays). ``Backend`` is the contract a new backend
implements (base.py: five abstract methods; ``evaluators`` makes a plan's guards and drives
callable); ``Row`` and ``StatePlan`` are what those methods are given. Backends are picked by
name through ``thymio_fsm.backend_class``, imported when first asked for.
"""
from .base import Backend, Evaluated, evaluators
from .plan import Row, StatePlan, TickPlan, lower

__all__ = ["Backend", "Evaluated", "evaluators", "Row", "StatePlan", "TickPlan", "lower"]
