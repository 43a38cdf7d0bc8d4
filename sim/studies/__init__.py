"""Studies made of many runs: the report's stress tests (stress*), parameter sweeps (sweep), the
fidelity table against Enki (fidelity), sensor calibration from logs (calibrate) and trace
comparison (compare).
"""
__all__: list[str] = []
