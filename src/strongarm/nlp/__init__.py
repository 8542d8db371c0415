"""The NLP layer: the spline trajectory problem and the solvers that solve it.

The problem (``problem``: decision vector, boundary conditions, constraint points), its
point functions compiled to C (``pointwise``, ``compiled``), strongarm's elastic SQP
(``sqp``) and the solver front end (``solvers``: SQP, IPOPT, CasADi's sqpmethod).
Imports ``model/`` and the shared modules.
"""
