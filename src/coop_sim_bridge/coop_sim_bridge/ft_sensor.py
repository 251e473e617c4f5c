"""Wrist force/torque sensor measurement model (ESTUN profile), numpy only.

Convention of the reading (like a strain-gauge F/T sensor between flange and tool): the wrench
that the **tool side** (tool, and through the grasp the object) applies **on the sensor**,
expressed in the sensor frame (the flange frame ``tool0``), moment about the sensor origin,
``[f; mu]`` [N, N m]:

    w_meas = w_true + bias + n,   n ~ N(0, diag(noise_std^2))                  (per sample)

At rest, without contact, ``w_true`` is the tool's weight (:func:`tool_gravity_wrench`); holding
the object it is the tool's weight and inertia plus the object's wrench on the end effector
(``-h_k`` moved to the sensor origin). The noise generator is seeded, so a run is reproducible.
The sensor is not gravity compensated: like the real one, compensation (at start-up) is the
consumer's job.
"""

from __future__ import annotations

import numpy as np

from coop_estimator.validation import as_vector


class FtSensorModel:
    """Bias + white Gaussian noise on a true wrench.

    Args:
        bias: (6,) [N, N m] constant offset, sensor frame.
        noise_std: (6,) [N, N m] standard deviations >= 0.
        rng: the generator drawing the noise (one per sensor, seeded by the caller).
    """

    def __init__(self, bias: object, noise_std: object, rng: np.random.Generator) -> None:
        self.bias = as_vector("bias", bias, 6, freeze=True)
        self.noise_std = as_vector("noise_std", noise_std, 6, freeze=True)
        self._rng = rng

    def measure(self, wrench_true: np.ndarray) -> np.ndarray:
        """One reading (6,) [N, N m] of the true sensor wrench (6,) (sensor frame, about its origin)."""
        return wrench_true + self.bias + self.noise_std * self._rng.standard_normal(6)


def tool_gravity_wrench(R_world_sensor: np.ndarray, mass: float, com_sensor: np.ndarray,
                        gravity_world: np.ndarray) -> np.ndarray:
    """The static reading of a tool's weight (6,) [N, N m] in the sensor frame.

    Args:
        R_world_sensor: (3, 3) sensor orientation in world.
        mass: [kg] tool mass.
        com_sensor: (3,) [m] tool CoM in the sensor frame.
        gravity_world: (3,) [m/s^2] gravity in world.

    Returns:
        [f; mu] with f = R^T m g (the weight pulls on the sensor) and mu = c x f.
    """
    f = R_world_sensor.T @ (mass * np.asarray(gravity_world, dtype=np.float64))
    return np.concatenate([f, np.cross(np.asarray(com_sensor, dtype=np.float64), f)])
