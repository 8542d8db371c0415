"""A UR5 carrying 6 kg at its tool flange, within the limits its URDF gives.

No limits are written here: ``sa.Request`` takes the robot's own (the URDF's effort,
velocity and position limits, ``Limits.from_urdf``), and the result says so.

    python examples/ur5_urdf_limits.py
"""

import numpy as np

import strongarm as sa

if __name__ == "__main__":
    robot = sa.example_robot("ur5", payload=sa.Payload(6.0, frame="tool0"))
    task = sa.Task(start_position=[0.0, -1.57, -1.2, -1.57, -1.57, 0.0],
                   end_position=[1.2, -1.2, -1.6, -1.2, -1.57, 0.5], name="ur5-move")
    result = sa.solve(sa.Request(robot, task, n_splines=4, n_points=40), starts=4, seed=0)
    limits = robot.default_limits()
    print(result)
    print("limits from:", limits.sources)
    if result.success:
        print("peak |qd| / URDF velocity limit:",
              np.round(np.abs(result.qd).max(axis=0) / limits.max_velocity, 3))
        print("peak |tau| / URDF effort limit:",
              np.round(np.abs(result.tau).max(axis=0) / limits.torque_upper, 3))
