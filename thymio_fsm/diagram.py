"""A machine as a Mermaid or Graphviz dot diagram: text only, nothing to install."""
from __future__ import annotations

from .lang import expr as E
from .lang.spec import MachineSpec


def _label(tr) -> str:
    text = E.to_text(tr.guard)
    if tr.debounce:
        text += f" for {tr.debounce}"
    return text


def mermaid(spec: MachineSpec) -> str:
    lines = ["stateDiagram-v2", f"    [*] --> {spec.initial}"]
    for name, st in spec.states.items():
        desc = (st.description or name).replace(":", " -").replace('"', "'")
        lines.append(f"    {name} : {desc}")
    for name in spec.states:
        for tr in spec.transitions_from(name):
            # Mermaid labels end at ':' and mangle '<'/'>': use the mathematical signs instead
            guard = (_label(tr).replace(":", " ").replace(">=", "≥").replace("<=", "≤")
                     .replace("<", "‹").replace(">", "›"))
            lines.append(f"    {name} --> {tr.dest} : {guard}")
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
    for name in spec.states:
        for tr in spec.transitions_from(name):
            lines.append(f"    {q(name)} -> {q(tr.dest)} [label={q(_label(tr))}];")
    lines.append("}")
    return "\n".join(lines) + "\n"
