"""The paths layer: collision-free joint paths and their timing.

``path`` (path types, the batched state checker, OMPL's planners, TOPP-RA timing) and
``pathtimed`` (a certified spline plan along a timed path: the anytime request's first
answer). Imports ``certify/``, ``baselines/``, ``display/`` and below; the planner seeds its
starts from these paths.
"""
