"""Adapters that run a machine on something real: a Thymio II (tdmclient), CoppeliaSim (ZeroMQ remote API).

Each keeps the unit conversions and the odometry as pure functions, and its I/O loop always
leaves the motors stopped, whatever ends it.
"""
from .odometry import Odometry

__all__ = ["Odometry"]
