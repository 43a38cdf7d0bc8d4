"""The language: untrusted YAML -> a checked, typed, frozen MachineSpec.

``yamlio`` reads bounded, located YAML; ``loader`` builds a spec (extends, overrides, derived
params) and reports every problem at ``path:line:col``; ``expr`` is the one expression parser
and type checker (condition, number, colour, and units); ``functions`` the one table of built-in
functions; ``validate`` the whole-machine checks; ``dump`` and ``schema`` write specs back out.
"""
from .loader import load_spec, loads_spec
from .spec import Action, Debounce, MachineSpec, ParamSpec, StateSpec, TransitionSpec

__all__ = ["load_spec", "loads_spec", "MachineSpec", "ParamSpec", "StateSpec", "TransitionSpec", "Action",
           "Debounce"]
