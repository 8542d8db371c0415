"""The paper's test problems, kept as small classes that cite their source (scipy style).

Gallant & Gosselin, "Parametric trajectory optimisation for increased payload",
Trans. CSME 40(1), 2016 (text in shared/paper).
"""

from __future__ import annotations


class PaperRR:
    """Table 2: the planar RR arm. Static effort (§3.2.4) at theta1 = theta2 = 0.

    Holding torques computed by hand with g = 9.81 m/s^2:
    tau1 = g (m1 a1 + m2 (L1 + a2)) = 9.81 * 0.083409 = 0.818242 N*m,
    tau2 = g m2 a2 = 9.81 * 0.016445 = 0.161325 N*m.
    """

    static_effort = (0.818242, 0.161325)


class T1At50_75:
    """Task T1 (Table 3) at 50 % / 75 % of static effort, 6 splines.

    The paper reports T = 0.7578 s with the limits enforced at N = 100 points (§3.3);
    its Bang-bang time is 0.7 s. The issue's acceptance bound for a trajectory certified
    between the points is T <= 0.760 s.
    """

    task = "T1"
    percent = (50, 75)
    n_splines = 6
    paper_duration = 0.7578
    certified_bound = 0.760
    bangbang_duration = 0.7
