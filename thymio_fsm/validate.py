"""Whole-machine checks: targets, reachability, dead ends, shadowed guards."""
from __future__ import annotations

from . import expr as E
from .errors import Problem
from .spec import MachineSpec


def _always_true(tree) -> bool:
    return isinstance(tree, E.Bool) and tree.value


def _conjuncts(tree) -> set:
    if isinstance(tree, E.BoolOp) and tree.op == "and":
        return set(tree.operands)
    return {tree}


def _shadows(earlier, later) -> bool:
    """True when ``earlier`` fires whenever ``later`` would: later can never be the one that fires."""
    if earlier.debounce is not None:
        return False
    if _always_true(earlier.guard):
        return True
    # later = A and B and ...; earlier's conjuncts all among them -> earlier holds whenever later does
    return _conjuncts(earlier.guard) <= _conjuncts(later.guard)


def validate(spec: MachineSpec) -> list[Problem]:
    problems: list[Problem] = []
    # reachability from the initial state (the loader already rejected unknown targets)
    seen = {spec.initial}
    todo = [spec.initial]
    while todo:
        s = todo.pop()
        for tr in spec.transitions_from(s):
            if tr.dest not in seen:
                seen.add(tr.dest)
                todo.append(tr.dest)
    for name, st in spec.states.items():
        if name not in seen:
            problems.append(Problem(st.loc, f"state {name!r} is unreachable from the initial state "
                                            f"{spec.initial!r}; add a transition to it or delete it "
                                            f"(in a variant: '{name}: null')"))
    for name, st in spec.states.items():
        outgoing = spec.transitions_from(name)
        if not outgoing and not st.terminal:
            problems.append(Problem(st.loc, f"state {name!r} has no way out; add a transition, or mark it "
                                            "'terminal: true' if the machine is meant to stop there",
                                    "warning"))
        for i, later in enumerate(outgoing):
            for earlier in outgoing[:i]:
                if _shadows(earlier, later):
                    problems.append(Problem(
                        later.loc, f"transition {later.label} can never fire in state {name!r}: "
                                   f"{earlier.label} (line {earlier.loc.line}) is checked first and holds "
                                   "whenever this one does", "warning"))
                    break
    return problems
