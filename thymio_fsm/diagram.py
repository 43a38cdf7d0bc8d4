"""A machine as a Mermaid or Graphviz dot diagram: text only, nothing to install."""
from __future__ import annotations

from .lang import expr as E
from .lang.spec import MachineSpec


def _label(tr) -> str:
    text = E.to_text(tr.guard)
    if tr.debounce:
        text += f" for {tr.debounce}"
    return text


def _where(tr) -> str:
    """What a machine-wide transition's box says: the states it is checked in."""
    return "any state" + (f" but {', '.join(tr.excepted)}" if tr.excepted else "")


def mermaid(spec: MachineSpec) -> str:
    def guard_text(tr):  # Mermaid labels end at ':' and mangle '<'/'>': use the mathematical signs instead
        return (_label(tr).replace(":", " ").replace(">=", "≥").replace("<=", "≤")
                .replace("<", "‹").replace(">", "›"))
    lines = ["stateDiagram-v2", f"    [*] --> {spec.initial}"]
    for name, st in spec.states.items():
        desc = (st.description or name).replace(":", " -").replace('"', "'")
        lines.append(f"    {name} : {desc}")
    # a machine-wide ('always') transition is drawn once, from a box naming where it applies: drawn
    # from every state it made the diagram one edge per state wide (issue 25: 7,589 px)
    for k, tr in enumerate(spec.always):
        lines.append(f'    state "{_where(tr)}" as __always{k}')
        lines.append(f"    __always{k} --> {tr.dest} : {guard_text(tr)}")
    for name in spec.states:
        for tr in spec.states[name].transitions:
            lines.append(f"    {name} --> {tr.dest} : {guard_text(tr)}")
        if spec.states[name].terminal:
            lines.append(f"    {name} --> [*]")
    return "\n".join(lines) + "\n"


def dot(spec: MachineSpec) -> str:
    def q(s: str) -> str:
        return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'

    lines = [f"digraph {q(spec.name)} {{", "    rankdir=LR;", "    node [shape=box, style=rounded];",
             '    __start [shape=point, label=""];', f"    __start -> {q(spec.initial)};"]
    for name, st in spec.states.items():
        shape = ", peripheries=2" if st.terminal else ""
        lines.append(f"    {q(name)} [tooltip={q(st.description)}{shape}];")
    for k, tr in enumerate(spec.always):  # once, from a note of where it applies (as in mermaid above)
        lines.append(f"    __always{k} [shape=note, style=dashed, label={q(_where(tr))}];")
        lines.append(f"    __always{k} -> {q(tr.dest)} [label={q(_label(tr))}, style=dashed];")
    for name in spec.states:
        for tr in spec.states[name].transitions:
            lines.append(f"    {q(name)} -> {q(tr.dest)} [label={q(_label(tr))}];")
    lines.append("}")
    return "\n".join(lines) + "\n"


__all__ = ["mermaid", "dot"]
