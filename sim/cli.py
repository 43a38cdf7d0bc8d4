"""Placeholder replaced below."""
def register_run(sub):
    pass
