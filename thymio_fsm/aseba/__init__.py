"""A machine on the Thymio's own virtual machine: the tick plan compiled to Aseba (compile.py), in
16-bit fixed point proved not to overflow (fixed.py, expressions.py), and a client of the Aseba
protocol with the harness that runs a program in Aseba Playground (link.py, vm.py)."""
from .compile import Program, compile_machine

__all__ = ["Program", "compile_machine"]
