"""The paper's numbers, in one place (imports nothing from strongarm).

Gallant & Gosselin (2016), "Parametric trajectory optimisation for increased payload",
Trans. CSME 40(1); full text in shared/paper.
"""

from __future__ import annotations

# §3.3 (Results): "The trajectory times of the Bang-bang optimal trajectories for each
# task were 0.7, 0.64, 0.9, and 0.85 s", for the planar RR arm of Table 2, the tasks of
# Table 3 and torque limits of 50 % (joint 1) and 75 % (joint 2) of the static effort
# (§3.2.4). Seconds.
BANGBANG_DURATIONS: dict[str, float] = {"T1": 0.7, "T2": 0.64, "T3": 0.9, "T4": 0.85}
PERCENT_OF_STATIC = (50.0, 75.0)  # the limits at which the durations above hold (%)
TASKS = ("T1", "T2", "T3", "T4")  # Table 3
SPLINES = tuple(range(2, 11))  # §3.2.2: two to ten splines
# Table 4: the 15 effort limits of the second analysis, % of static effort; joint 2 is
# 1.5 x joint 1 (the 2:3 ratio of the first analysis).
LEVELS_JOINT1: tuple[float, ...] = (100, 90, 80, 70, 60, 50, 40, 34, 28, 24, 20, 16, 12,
                                    10, 8)
LEVELS_JOINT2: tuple[float, ...] = tuple(1.5 * p for p in LEVELS_JOINT1)
T1_SIX_SPLINES_DURATION = 0.7578  # s, §3.3: the smooth T1 trajectory of Fig. 5
