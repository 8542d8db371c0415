"""The work a request may spend beside its own starts: seeds, bounds, failure explanation.

A request's size is its random starts: the work it asks for. The seeds of
:mod:`strongarm.planning.seeds` (the time-optimal trajectory fitted to splines, the
minimum-effort spline solution), the minimum-effort bound
(:mod:`strongarm.baselines.effortbound`, reported beside effort results and used to say
why a search failed) and the failure explanation (:func:`strongarm.planning.bounds.
explain_failure`) each cost direct-transcription solves -- one effort-bound guess
costs as much as dozens of random starts. :class:`Budget` scales them with the request,
counted in work (guesses; each guess's IPOPT iterations are capped by
:mod:`strongarm.baselines`), never in seconds, so that an answer does not depend on the
machine: a request of :data:`FULL_STARTS` starts or more gets what ``strongarm
bangbang`` computes (and shares its cache); a smaller one gets fewer guesses, and
below :data:`MIN_BOUND_GUESSES` affordable guesses the bound is not computed at all --
a cached one is used, else the message says it was skipped and how to get it.

Cheap answers come first wherever they settle the question: a cached baseline, an
effort bound above 1 (no torque history found does the task: no effort seed can be
feasible), a time-optimal duration beyond ``max_duration``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .. import defaults

FULL_STARTS = defaults.STARTS  # requests of this many random starts get full baselines
TIME_OPTIMAL_GUESSES = defaults.TIME_OPTIMAL_GUESSES
BOUND_GUESSES = defaults.BOUND_GUESSES
MIN_GUESSES = 1  # the time-optimal seed always gets its first guess, the straight line
MIN_BOUND_GUESSES = 4  # fewer would make "out of reach for any torque history" hollow


@dataclass(frozen=True)
class Budget:
    """What one request may spend on its seeds, bounds and failure explanation.

    Attributes
    ----------
    starts : int
        The request's random starts, from which the rest is derived.
    time_optimal_guesses : int
        Direct-transcription guesses of the time-optimal seed (>= 1).
    bound_guesses : int
        Guesses of the minimum-effort bound; 0: not computed (a cached one is used).
    refine : bool
        Whether a time-optimal seed computed here is refined into the baseline (mesh
        doubling, Bang-bang switching times) -- what the time-optimal ratio reports
        need; a seed alone does not. Refined from the same request size on as the bound.
    """

    starts: int
    time_optimal_guesses: int
    bound_guesses: int
    refine: bool = True

    @classmethod
    def for_request(cls, starts: int) -> Budget:
        """The budget of a request of ``starts`` random starts (see the module notes).

        Parameters
        ----------
        starts : int
            Random starts asked for (>= 0).

        Returns
        -------
        Budget
        """
        if isinstance(starts, bool) or int(starts) != starts or starts < 0:
            raise ValueError(f"starts must be an integer >= 0, got {starts}")
        share = min(1.0, int(starts) / FULL_STARTS)
        bound = math.floor(BOUND_GUESSES * share + 1e-9)
        return cls(int(starts), max(MIN_GUESSES, round(TIME_OPTIMAL_GUESSES * share)),
                   bound if bound >= MIN_BOUND_GUESSES else 0, bound >= MIN_BOUND_GUESSES)

    @classmethod
    def full(cls) -> Budget:
        """The budget of a full request (the baselines ``strongarm bangbang`` computes)."""
        return cls.for_request(FULL_STARTS)

    @property
    def computes_bound(self) -> bool:
        """Whether the minimum-effort bound may be computed (else only read from the cache)."""
        return self.bound_guesses > 0

    @staticmethod
    def bound_from() -> int:
        """The fewest random starts whose budget computes the effort bound."""
        return math.ceil(MIN_BOUND_GUESSES * FULL_STARTS / BOUND_GUESSES)

    def over(self, what: list[str], how: str) -> str:
        """The message for work this budget skipped: ``what`` it was, ``how`` to get it.

        Parameters
        ----------
        what : list of str
            What was not computed (each once, in order).
        how : str
            How to get it nevertheless.

        Returns
        -------
        str
        """
        items = list(dict.fromkeys(what))
        return (f"not computed, over budget ({self.starts} random starts; computed from "
                f"{self.bound_from()} on): {' and '.join(items)}; {how}")


def rule() -> str:
    """The scaling rule in words (for help texts and the README)."""
    return (f"seeds and bounds scale with the random starts: the time-optimal seed gets "
            f"{TIME_OPTIMAL_GUESSES} guesses per {FULL_STARTS} starts (at least "
            f"{MIN_GUESSES}; refined into the baseline from {Budget.bound_from()} starts "
            f"on), the minimum-effort bound {BOUND_GUESSES} per {FULL_STARTS} (computed "
            f"from {Budget.bound_from()} starts on, else only read from the cache); "
            f"{FULL_STARTS} or more: the full baselines of strongarm bangbang")
