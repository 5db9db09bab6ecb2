"""A robot's kinematic limits and a sampled trajectory: the value types planner, replay and sim
share (one definition each)."""

from __future__ import annotations

__all__ = ["RobotParams", "Trajectory"]

from dataclasses import dataclass

import numpy as np
from pydantic import Field
from pydantic.dataclasses import dataclass as pydantic_dataclass

from kg.arrays import FloatArray


@pydantic_dataclass(frozen=True)
class RobotParams:
    """A differential-drive robot's kinematic limits (SI units).

    The defaults are what the planner assumes for a robot the store says nothing about; a plan
    document always carries the values it was planned with, so no executor falls back to them.
    Non-positive or non-finite values raise ``pydantic.ValidationError`` naming the field.
    """

    id: str = Field(min_length=1)
    max_speed: float = Field(default=1.0, gt=0, allow_inf_nan=False)
    max_acceleration: float = Field(default=0.5, gt=0, allow_inf_nan=False)
    footprint_radius: float = Field(default=0.4, ge=0, allow_inf_nan=False)
    wheel_base: float = Field(default=0.5, gt=0, allow_inf_nan=False)
    wheel_radius: float = Field(default=0.1, gt=0, allow_inf_nan=False)

    def wheel_speeds(self, v: float, w: float) -> tuple[float, float]:
        """Left and right wheel speeds (rad/s) for body speed ``v`` (m/s) and yaw rate ``w``.

        >>> RobotParams("r", wheel_base=0.5, wheel_radius=0.1).wheel_speeds(1.0, 2.0)
        (5.0, 15.0)
        """
        half = 0.5 * self.wheel_base
        return ((v - w * half) / self.wheel_radius, (v + w * half) / self.wheel_radius)


@dataclass(frozen=True)
class Trajectory:
    """One robot's sampled motion: per sample ``k`` the time ``t[k]`` (s), the pose
    ``(x[k], y[k], yaw[k])`` (m, rad, map frame), the body speed ``v[k]`` (m/s, negative when
    reversing) and yaw rate ``w[k]`` (rad/s)."""

    robot: str
    t: FloatArray
    x: FloatArray
    y: FloatArray
    yaw: FloatArray
    v: FloatArray
    w: FloatArray

    def __post_init__(self) -> None:
        n = len(self.t)
        for name in ("x", "y", "yaw", "v", "w"):
            if len(getattr(self, name)) != n:
                raise ValueError(f"trajectory of {self.robot}: {name} has not {n} samples")

    def __len__(self) -> int:
        return len(self.t)

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0]) if len(self.t) else 0.0

    def positions_at(self, t: FloatArray) -> FloatArray:
        """``(n, 2)`` positions at times ``t`` (linear between samples, held outside them)."""
        return np.stack([np.interp(t, self.t, self.x), np.interp(t, self.t, self.y)], axis=1)
