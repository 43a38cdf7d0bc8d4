"""A machine on the Thymio's own virtual machine: the tick plan compiled to Aseba (compile.py), in
16-bit fixed point proved not to overflow (fixed.py, expressions.py); the program that runs on the
robot by itself (robot.py) and its command line (cli.py, untethered.py); a client of the Aseba
protocol (link.py), Aseba Playground as a test bench (vm.py) and its true pose over D-Bus (bus.py)."""
from .compile import Program, compile_machine
from .robot import RobotTarget, compile_for_robot

__all__ = ["Program", "compile_machine", "RobotTarget", "compile_for_robot"]
