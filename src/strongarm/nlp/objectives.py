"""The objectives of the trajectory NLP, each owning its decision variable and bounds.

* ``time``: T (s), the paper's objective;
* ``energy``: E = integral over [0, T] of sum_j tau_j(t)^2 dt (N^2 m^2 s), by the
  trapezoidal rule on the N samples;
* ``weighted``: ``time_weight * T + energy_weight * E``;
* ``effort``: the limit scale s, a variable after T: every limit that scales with the
  actuator becomes s times its value (the torque rows' ``torque_scale``), s minimised;
* ``payload``: the payload mass over ``payload_scale``, a variable after T: the torques
  are affine in it, ``tau(m) = tau(0) + m (tau(1 kg) - tau(0))``, and it is maximised.
"""

from __future__ import annotations

# bounds of the effort objective's limit scale s (fraction of the given limits)
MIN_LIMIT_SCALE, MAX_LIMIT_SCALE = 1e-4, 1e3


class Objective:
    """The time objective, and the interface of the others.

    Attributes
    ----------
    name : str
        ``ProblemOptions.objective``.
    lower, upper, start : list of float
        Bounds and first value of the objective's own variables (after T).
    linear : bool
        ``f`` is ``sign * x[index]`` (what :mod:`strongarm.nlp.pointwise` evaluates).
    """

    name = "time"
    lower: list = []
    upper: list = []
    start: list = []
    linear, sign = True, 1.0

    def __init__(self, options):
        self.options = options

    @property
    def n_variables(self) -> int:
        """Variables after T."""
        return len(self.lower)

    def index(self, problem) -> int:
        """Index into x of a linear objective's variable."""
        return problem.t_index

    def torque_scale(self, ks, x):
        """The factor on the limits that scale with the actuator (symbolic)."""
        return ks

    def torque(self, robot, q, qd, qdd, x):
        """The robot's torques at one point (symbolic)."""
        return robot.inverse_dynamics_sym(q, qd, qdd)

    def value(self, x, duration, energy):
        """f as a CasADi expression of the decision vector, T and the energy."""
        return duration


class Energy(Objective):
    """The quadrature energy (N^2 m^2 s)."""

    name, linear = "energy", False

    def value(self, x, duration, energy):
        return energy


class Weighted(Objective):
    """``time_weight * T + energy_weight * E``."""

    name, linear = "weighted", False

    def value(self, x, duration, energy):
        return self.options.time_weight * duration + self.options.energy_weight * energy


class Effort(Objective):
    """The limit scale s, minimised; the limits that scale with the actuator are s times
    their value."""

    name = "effort"
    lower, upper, start = [MIN_LIMIT_SCALE], [MAX_LIMIT_SCALE], [1.0]

    def index(self, problem) -> int:
        return problem.n_x - 1

    def torque_scale(self, ks, x):
        return ks * x[-1]  # the limit scale is a decision variable

    def value(self, x, duration, energy):
        return x[-1]


class Payload(Objective):
    """The payload mass (over ``payload_scale`` kg), maximised.

    Parameters
    ----------
    options : ProblemOptions
    robot : RobotModel
        Its payload's frame, offset and inertia per kg.
    """

    name, sign = "payload", -1.0

    def __init__(self, options, robot):
        from ..model.robots.payload import with_payload_mass

        super().__init__(options)
        self.lower, self.upper, self.start = [0.0], [options.max_payload
                                                     / options.payload_scale], [0.0]
        # tau(m) = tau(0) + m (tau(1 kg) - tau(0)): exact, the inertia scales with m
        self.bare = with_payload_mass(robot, 0.0)
        self.unit = with_payload_mass(robot, 1.0)

    def index(self, problem) -> int:
        return problem.n_x - 1

    def torque(self, robot, q, qd, qdd, x):
        t0 = self.bare.inverse_dynamics_sym(q, qd, qdd)
        return t0 + (self.options.payload_scale * x[-1]) * (
            self.unit.inverse_dynamics_sym(q, qd, qdd) - t0)

    def value(self, x, duration, energy):
        return -x[-1]


OBJECTIVES = {c.name: c for c in (Objective, Energy, Weighted, Effort, Payload)}


def objective(options, robot) -> Objective:
    """The objective part of ``options.objective`` for ``robot``."""
    kind = OBJECTIVES[options.objective]
    return kind(options, robot) if kind is Payload else kind(options)
