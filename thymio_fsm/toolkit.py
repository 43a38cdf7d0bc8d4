"""What a tool built on thymio_fsm may use beyond ``thymio_fsm`` itself: the simulator (``sim``) uses
this and nothing else of the library's insides (.importlinter holds it to that), and so may yours.

- reading untrusted YAML with every node's place: ``read_yaml``, ``YMap``, ``YScalar``, ``YSeq``,
  ``describe`` (a node in words, for a message);
- quantities with units: ``parse_quantity``, ``UnitError``, ``finite_float``, ``short``, and ``UNIT``,
  each dimension's SI unit;
- a reading's range, ``READING_LOW`` and ``READING_HIGH`` (0 and 1023);
- the language's names: ``NAME`` (a colour, param or sensor name), ``RESERVED``, ``DEFAULT_COLOURS``
  (the report's readings);
- ``dump``: a MachineSpec as the YAML that loads back to it;
- ``jit`` and ``numba``: the one switch for compiled kernels (numba, when installed and wanted);
- ``BatchController``: N controllers ticked over arrays (what ``thymio_fsm.load_batch`` returns);
- a command plugin's helpers (``thymio_fsm.commands`` entry points): ``parse_sets``, ``number``,
  ``output_file``, ``write_via_temp``, ``atomic_write``, the exit codes, and ``not_a_file`` for an
  input that must be a regular file.
"""
from __future__ import annotations

from .backends import jit
from .backends.jit import numba
from .backends.numpy import BatchController
from .cliargs import (EXIT_CHECK_FAILED, EXIT_INTERNAL, EXIT_OK, EXIT_USAGE, atomic_write, number, output_file,
                      parse_sets, write_via_temp)
from .inputs import not_a_file, read_json, size_of
from .lang.dims import UNIT
from .lang.dump import dump
from .lang.loader import DEFAULT_COLOURS, NAME, RESERVED
from .lang.sensors import PROXIMITY
from .lang.units import UnitError, finite_float, parse_quantity, short
from .lang.yamlio import YMap, YScalar, YSeq, describe, read_yaml
from .runtime import READING_HIGH, READING_LOW

__all__ = ["read_yaml", "YMap", "YScalar", "YSeq", "describe", "parse_quantity", "UnitError", "finite_float",
           "short", "UNIT", "NAME", "RESERVED", "DEFAULT_COLOURS", "dump", "jit", "numba", "BatchController",
           "parse_sets", "number", "output_file", "write_via_temp", "atomic_write", "not_a_file", "read_json", "size_of",
           "EXIT_OK", "EXIT_CHECK_FAILED", "EXIT_USAGE", "EXIT_INTERNAL", "READING_LOW", "READING_HIGH",
           "PROXIMITY"]
