"""The runs: one robot (run), N robots at once (batch), Enki as the world (enki), traces as CSV
(traceio) and worker pools (workers).
"""
__all__: list[str] = []
