"""Whole-machine checks: targets, reachability, dead ends, shadowed guards."""
from __future__ import annotations

from . import expr as E
from ..errors import Problem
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
        # a machine of one state is a reactive controller (machines/explorer.yaml): it has nowhere to go
        if not outgoing and not st.terminal and len(spec.states) > 1:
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
        if st.terminal and st.transitions:
            problems.append(Problem(st.loc, f"state {name!r} is marked 'terminal: true' but has transitions: a "
                                            "terminal state is one the machine stops in; drop 'terminal' or its "
                                            "transitions", "warning"))
    problems.extend(_traps(spec))
    return problems


def _traps(spec: MachineSpec) -> list[Problem]:
    """Sets of states that can never be left: strongly connected, no transition out, none terminal.

    A robot behaviour runs for ever, so its main loop is such a set by design (square_track's
    lanes and corners): the largest one is taken as the main loop and not warned about. Every
    other closed set is a trap the robot can fall into and never leave (a <-> b beside the main
    loop). A single state with no way out is the dead-end warning above.
    """
    graph = {s: {tr.dest for tr in spec.transitions_from(s)} for s in spec.states}
    index, low, stack, on_stack, out = {}, {}, [], set(), []
    counter = [0]

    def strongconnect(v):  # Tarjan's algorithm, iterative over each node's successors
        work = [(v, iter(sorted(graph[v])))]
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        while work:
            node, it = work[-1]
            for w in it:
                if w not in index:
                    index[w] = low[w] = counter[0]
                    counter[0] += 1
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                    break
                if w in on_stack:
                    low[node] = min(low[node], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on_stack.discard(w)
                        comp.append(w)
                        if w == node:
                            break
                    out.append(comp)

    for v in spec.states:
        if v not in index:
            strongconnect(v)
    problems = []
    order = list(spec.states)
    closed = [c for c in out if len(c) >= 2 and all(graph[s] <= set(c) for s in c)]
    main = max(closed, key=lambda c: (len(c), -min(order.index(s) for s in c)), default=None)
    for comp in closed:
        if comp is not main and not any(spec.states[s].terminal for s in comp):
            names = sorted(comp, key=order.index)
            first = spec.states[names[0]]
            problems.append(Problem(first.loc, f"states {', '.join(repr(n) for n in names)} can never be left: "
                                               "every transition from them leads back among them, away from the "
                                               f"machine's main loop ({', '.join(sorted(main, key=order.index)[:3])}"
                                               "...); add a way out, or mark one 'terminal: true' if the machine "
                                               "is meant to stay", "warning"))
    return problems


__all__ = ["validate"]
