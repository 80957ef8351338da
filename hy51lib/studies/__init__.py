"""One study per section of the paper, each with ``validate(params)`` and ``compute(params) -> dict``.

A study is a module, or a package when its section has several parts (``captures``:
parameters, walks, statistics, grid studies, the ODE as arbiter, stickiness, the maps
compared).  It validates its parameters, runs the experiments through the public API
(and ``run/`` for caches and ensembles) and returns plain results; the section's
notebook plots them and saves them.
"""
