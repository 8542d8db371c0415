"""How weak may the RR arm's actuators be for task T3 within 5 s? Smooth and unrestricted.

    python examples/least_effort.py
"""

import strongarm as sa

if __name__ == "__main__":
    robot = sa.PlanarRR()
    task = sa.paper_task("T3")
    limits = sa.Limits.percent_of_static(robot, [100, 150])
    # random starts only (init="seeded" would fit the 32-guess bound first: a one-off
    # of a minute or two per task, cached)
    request = sa.Request(robot, task, limits, objective="effort", max_duration=5.0)
    smooth = sa.solve(request, starts=10, seed=0, init="random")
    bound = sa.solve_effort_bound(request, guesses=8)
    print(f"smooth, 6 splines: {smooth.limit_scale:.4f} x the limits (T = "
          f"{smooth.duration:.3f} s)")
    print(f"any torque history found: {bound.limit_scale:.4f} x (T = {bound.duration:.3f} s)")
    print(f"the spline restriction costs a factor {smooth.limit_scale / bound.limit_scale:.2f}")
