"""The questions layer: questions asked of the planner.

The heaviest payload and the payload--duration trade-off curve (``payload``). Imports
``planning/`` and everything below it.
"""
