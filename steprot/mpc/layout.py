"""Layout of the decision vector and the small value types the QP is built from."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Layout:
    """Column indices of the decision vector for a horizon ``N`` and ``J`` free steps.

    ``z = [jerk_x (N) | step_x (J) | jerk_y (N) | step_y (J) | yaw (J)]``: axis by axis, so
    that the Hessian is block diagonal and its inverse Cholesky factor upper triangular.
    """

    horizon: int
    free_steps: int

    @property
    def axis_size(self) -> int:
        """Variables per horizontal axis (jerks and step coordinates)."""
        return self.horizon + self.free_steps

    @property
    def size(self) -> int:
        """Length of ``z``."""
        return 2 * self.axis_size + self.free_steps

    def jerk(self, axis: int) -> slice:
        """Columns of the jerks of an axis (0 = x, 1 = y)."""
        start = axis * self.axis_size
        return slice(start, start + self.horizon)

    def step(self, axis: int) -> slice:
        """Columns of the free step coordinates of an axis."""
        start = axis * self.axis_size + self.horizon
        return slice(start, start + self.free_steps)

    @property
    def yaw(self) -> slice:
        """Columns of the free step yaws."""
        return slice(2 * self.axis_size, self.size)


@dataclass(frozen=True)
class Iterate:
    """A point of the decision space, the linearisation point of a Newton iteration.

    Attributes:
        jerk: (N, 2) jerks [m/s^3].
        steps: (J, 2) free footstep positions [m].
        yaws: (J,) free footstep yaws [rad].
    """

    jerk: np.ndarray
    steps: np.ndarray
    yaws: np.ndarray

    def vector(self) -> np.ndarray:
        """The decision vector ``z``."""
        return np.concatenate(
            [self.jerk[:, 0], self.steps[:, 0], self.jerk[:, 1], self.steps[:, 1], self.yaws]
        )

    @classmethod
    def from_vector(cls, z: np.ndarray, layout: Layout) -> Iterate:
        """Split a decision vector into its parts."""
        return cls(
            jerk=np.stack([z[layout.jerk(0)], z[layout.jerk(1)]], axis=1),
            steps=np.stack([z[layout.step(0)], z[layout.step(1)]], axis=1),
            yaws=np.array(z[layout.yaw]),
        )


@dataclass(frozen=True)
class Support:
    """The fixed support foot (footstep 0).

    Attributes:
        position: (2,) foot centre [m].
        yaw: Foot yaw [rad].
        side: +1 left, -1 right.
    """

    position: np.ndarray
    yaw: float
    side: int
