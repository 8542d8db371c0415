"""The questions layer: questions asked of the planner.

The heaviest payload (``payload``, by one of the ways in ``search``, from the bounds in
``capacity``), the widest payload interval around a mass (``interval``) and the
payload--duration trade-off curve (``curve``); their answers in ``answers``. Imports
``planning/`` and everything below it.
"""
