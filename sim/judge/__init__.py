"""Judging runs: laps and corners along a centre-line (metrics), start places and hypothesis
strategies of start poses (places, strategies), and the floor check (floorcheck).
"""
__all__: list[str] = []
