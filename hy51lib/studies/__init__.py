"""One module per section of the paper, each with ``compute(params) -> dict``.

A study validates its parameters, runs the experiments through the public API (and
``run/`` for caches and ensembles) and returns plain results; the section's notebook
plots them and saves them.
"""
