"""The paths layer: collision-free joint paths and their timing.

``types`` (what the questions answer), ``checker`` (the batched state checker), ``ompl``
(OMPL's planners: the only module that imports OMPL), ``path`` (``plan_path``: a
certified collision-free path), ``timing`` (TOPP-RA along it) and ``pathtimed`` (a
certified spline plan along a timed path: the anytime request's first answer). Imports
``certify/``, ``baselines/``, ``display/`` and below; the planner seeds its starts from
these paths.
"""
