"""The heaviest point mass the RR arm can carry through T1 with 0.8 and 0.25 N*m.

    python examples/heaviest_payload.py
"""

import strongarm as sa

if __name__ == "__main__":
    robot = sa.PlanarRR()
    task = sa.paper_task("T1")
    limits = sa.Limits.symmetric([0.8, 0.25])  # N*m
    res = sa.max_payload(sa.Request(robot, task, limits, n_splines=6), starts=4, seed=0,
                         resolution=0.05)
    print(f"max payload {res.max_payload_kg:.3g} kg; static capacity "
          f"{res.static_capacity_kg:.3g} kg ({res.static_reason})")
