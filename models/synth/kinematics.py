"""Rigid-body kinematics of a sensor fixed to the airframe, vectorised over time samples.

Frames as in :mod:`models.gear.result`: world ``W`` runway-fixed (x along the centreline, y left,
z up), body ``B`` (x forward, y left, z up). Recorders use the aerospace convention (body x
forward, y right, z down; roll right-wing-down, pitch nose-up, yaw nose-right positive): vector
components convert with :data:`FLU_TO_FRD`, attitudes with ``models.gear.kinematics``.
"""

from __future__ import annotations

import numpy as np

from models.flight_data.parameters import G0
from models.gear.kinematics import cross

#: component signs from the y-left/z-up frames used in gearlife to the aerospace y-right/z-down frames
FLU_TO_FRD = np.array([1.0, -1.0, -1.0])

#: gravitational acceleration in W, m/s^2
GRAVITY_WORLD = np.array([0.0, 0.0, -G0])


def point_velocity(velocity: np.ndarray, angular_velocity: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """Velocity in B, m/s, (n, 3), of the airframe point at ``offset`` (3,) m from the CG in B."""
    return velocity + cross(angular_velocity, offset)


def point_acceleration(
    acceleration: np.ndarray, angular_velocity: np.ndarray, angular_acceleration: np.ndarray, offset: np.ndarray
) -> np.ndarray:
    """Classical acceleration in B, m/s^2, (n, 3), of the airframe point at ``offset`` (3,) m from the CG.

    ``a_P = a_CG + alpha x r + omega x (omega x r)`` (tangential and centripetal terms).
    """
    centripetal = cross(angular_velocity, cross(angular_velocity, offset))
    return acceleration + cross(angular_acceleration, offset) + centripetal


def specific_force(acceleration: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """What an accelerometer triad reads in B, m/s^2, (n, 3): ``a - g`` resolved in body axes.

    ``acceleration`` (n, 3) is the classical acceleration in B, ``rotation`` (n, 3, 3) W<-B; at
    rest on level ground the reading is (0, 0, +g).
    """
    return acceleration - np.einsum("nji,j->ni", rotation, GRAVITY_WORLD)


def to_world(vectors: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """Body-axis vectors (n, 3) resolved in W with rotations W<-B (n, 3, 3)."""
    return np.einsum("nij,nj->ni", rotation, vectors)
