"""The decision vector of :class:`strongarm.nlp.problem.TrajectoryProblem` (paper eq. 1)::

    x = [z_11 .. z_(n1-1)1, z_12 .. z_(n2-1)2, ..., T (, s or the payload mass)]

its parts read and written (knots, T, the limit scale, the payload), the spline it stands
for, and the guesses it starts from."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from ..model.robots.base import RobotModel
from ..model.spline import SplineTrajectory


def merge_times(s: np.ndarray, extra, tol: float = 1e-12) -> np.ndarray:
    """Sorted union of two sets of normalised times, merging points closer than ``tol``
    (a knot 1e-16 from a grid point would otherwise make a degenerate pair)."""
    allt = np.sort(np.concatenate([np.asarray(s, float), np.asarray(extra, float)]))
    if allt.size == 0:
        return allt
    keep = np.r_[True, np.diff(allt) > tol]
    return allt[keep]


class DecisionVector:
    """What a problem's decision vector means: the interior knots of every joint, then T, then
    the objective's own variable. Mixed into :class:`~strongarm.nlp.problem.TrajectoryProblem`,
    whose robot, task, spline counts, options and objective it reads."""

    # ------------------------------------------------------------------ layout
    def knot_s(self) -> np.ndarray:
        """Normalised times (t/T) of every joint's interior knots, sorted, unique."""
        ks = [b.knot_s for b in self.bases]
        return merge_times(np.zeros(0), np.concatenate(ks) if ks else [])

    def split(self, x: np.ndarray) -> tuple[list[np.ndarray], float]:
        """Knot positions per joint and T from a decision vector.

        Parameters
        ----------
        x : ndarray
            Decision vector: knots of every joint, T (s) and, for the effort objective,
            the limit scale.
        """
        x = np.asarray(x, dtype=float).ravel()
        out, i = [], 0
        for nk in self.n_knots:
            out.append(x[i:i + nk])
            i += nk
        return out, float(x[self.t_index])

    def end_of(self, x: np.ndarray) -> np.ndarray:
        """The end posture (rad) of a decision vector: its variables with ``free_end``,
        else the task's.

        Parameters
        ----------
        x : ndarray
            Decision vector.
        """
        if not self.free_end:
            return self.task.end_position
        return np.asarray(x, dtype=float).ravel()[self.end_index:self.t_index].copy()

    def task_at(self, x: np.ndarray):
        """The task with the end posture of ``x`` (the task itself without ``free_end``).

        Parameters
        ----------
        x : ndarray
            Decision vector.
        """
        if not self.free_end:
            return self.task
        return replace(self.task, end_position=self.end_of(x))

    def duration_of(self, x: np.ndarray) -> float:
        """T (s) of a decision vector.

        Parameters
        ----------
        x : ndarray
            Decision vector: knots of every joint, T (s) and, for the effort objective,
            the limit scale.
        """
        return float(np.asarray(x, dtype=float).ravel()[self.t_index])

    def limit_scale_of(self, x: np.ndarray) -> float:
        """The limit scale s of a decision vector (1 unless the objective is effort).

        Parameters
        ----------
        x : ndarray
            Decision vector: knots of every joint, T (s) and, for the effort objective,
            the limit scale.
        """
        return float(np.asarray(x, dtype=float).ravel()[-1]) if self.effort else 1.0

    def payload_of(self, x: np.ndarray) -> float:
        """The payload mass (kg) of a decision vector (the robot's own unless the
        objective is payload).

        Parameters
        ----------
        x : ndarray
            Decision vector: knots of every joint, T (s) and the objective's variable.
        """
        if self.payload:
            return float(np.asarray(x, dtype=float).ravel()[-1]) * self.options.payload_scale
        from ..model.robots.payload import payload_mass

        return payload_mass(self.robot)

    def robot_at(self, x: np.ndarray) -> RobotModel:
        """The robot carrying the payload of ``x`` (``robot`` itself unless the objective
        is payload): what verification simulates.

        Parameters
        ----------
        x : ndarray
            Decision vector.
        """
        if not self.payload:
            return self.robot
        from ..model.robots.payload import with_payload_mass

        return with_payload_mass(self.robot, max(self.payload_of(x), 0.0))

    def join(self, knots: Sequence[Sequence[float]], duration: float,
             limit_scale: float = 1.0, payload: float = 0.0, end=None) -> np.ndarray:
        """Decision vector from knot positions per joint, T and (effort objective only)
        the limit scale.

        Parameters
        ----------
        knots : sequence of array_like
            Interior knot positions per joint (rad).
        duration : float
            T (s).
        limit_scale : float
            The effort objective's limit scale (ignored otherwise).
        payload : float
            The payload objective's mass (kg; ignored otherwise).
        end : array_like, optional
            The end posture (rad) with ``free_end`` (default the task's; ignored
            otherwise).
        """
        parts = [np.asarray(k, dtype=float).ravel() for k in knots]
        if len(parts) != len(self.n_knots):
            raise ValueError(f"knots given for {len(parts)} joints, problem has "
                             f"{len(self.n_knots)}")
        for j, (p, nk) in enumerate(zip(parts, self.n_knots, strict=True)):
            if p.size != nk:
                raise ValueError(f"joint {j} needs {nk} knots, got {p.size}")
        tail = ([duration, limit_scale] if self.effort else
                [duration, payload / self.options.payload_scale] if self.payload else [duration])
        if self.free_end:
            parts.append(np.asarray(self.task.end_position if end is None else end,
                                    dtype=float).ravel())
        return np.concatenate([*parts, tail])

    def with_x_of(self, other: DecisionVector, x: np.ndarray,
                  limit_scale: float | None = None) -> np.ndarray:
        """This problem's decision vector for ``other``'s vector ``x`` with the same
        number of knots (adds or drops the limit scale).

        Parameters
        ----------
        other : TrajectoryProblem
            A problem with the same knots (e.g. another objective).
        x : ndarray
            Its decision vector.
        limit_scale : float, optional
            Limit scale of the result (default: ``other``'s).
        """
        knots, duration = other.split(x)
        if limit_scale is None:
            limit_scale = other.limit_scale_of(x)
        return self.join(knots, duration, limit_scale, other.payload_of(x),
                         other.end_of(x))

    def trajectory(self, x: np.ndarray) -> SplineTrajectory:
        """The spline trajectory a decision vector describes.

        Parameters
        ----------
        x : ndarray
            Decision vector: knots of every joint, T (s) and, for the effort objective,
            the limit scale.
        """
        knots, duration = self.split(x)
        t = self.task
        return SplineTrajectory(t.start_position, t.start_velocity, self.end_of(x),
                                t.end_velocity, knots, duration, self._breaks())

    # ------------------------------------------------------------------ guesses
    def random_guess(self, rng: np.random.Generator, knot_range: float = np.pi,
                     duration: float | tuple[float, float] = 1.0) -> np.ndarray:
        """Paper §3.2.3: knot positions uniform in [-knot_range, knot_range] rad.

        ``duration`` is the initial T (s), or a (low, high) range to draw it from. The
        effort objective's limit scale starts at 1 (the given limits).

        Parameters
        ----------
        rng : numpy.random.Generator
            Random numbers.
        knot_range : float
            Knot positions are drawn from [-knot_range, knot_range] rad.
        duration : float or (float, float)
            Initial T (s), or a range to draw it from.
        """
        z = rng.uniform(-knot_range, knot_range, self.t_index)
        if np.ndim(duration):
            t0 = rng.uniform(*duration)
        else:
            t0 = float(duration)
        if self.free_end:  # the end posture starts at the task's (its IK branch)
            z[self.end_index:] = self.task.end_position
        return np.concatenate([z, [t0], self.objective_part.start])

    def straight_line_guess(self, duration: float = 1.0) -> np.ndarray:
        """Knots on the straight joint-space line from start to end position.

        Parameters
        ----------
        duration : float
            Initial T (s).
        """
        knots = []
        for j, b in enumerate(self.bases):
            s = b.knot_s
            knots.append(self.task.start_position[j]
                         + s * (self.task.end_position[j] - self.task.start_position[j]))
        return self.join(knots, duration)
