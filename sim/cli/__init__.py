"""The simulator's thymio-fsm subcommands, registered through the ``thymio_fsm.commands`` entry
points: run, calibrate and track (main), stress, sweep and compare.
"""
__all__: list[str] = []
