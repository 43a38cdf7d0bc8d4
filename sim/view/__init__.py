"""Pictures of runs: PNG plots (plot) and the HTML viewer (html, viewer.html, viewer.js).
"""
__all__: list[str] = []
