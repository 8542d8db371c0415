"""Plan the paper's task T1 on the built-in planar RR arm at 50 %/75 % of static effort.

    python examples/plan_rr.py     (writes t1_api.json and t1_api.png in the current directory)
"""

import strongarm as sa

if __name__ == "__main__":  # worker processes import this file again
    robot = sa.PlanarRR()  # Gallant & Gosselin (2016), Table 2
    task = sa.Task(start_position=[-2.09, 0.0], end_position=[1.01, 0.26])  # Table 3, T1
    limits = sa.Limits.percent_of_static(robot, [50, 75])  # % of the static effort
    request = sa.Request(robot, task, limits, n_splines=6)  # the question, stated once
    result = sa.solve(request, starts=20, seed=0)
    print(result)
    print(f"T = {result.duration:.6f} s; peak |tau| = {abs(result.tau).max(axis=0)} N*m "
          f"against {limits.torque_upper} N*m")
    result.save("t1_api.json")
    sa.plot(result, path="t1_api.png")
    again = sa.load_result("t1_api.json")
    print(f"read back: {again}")
