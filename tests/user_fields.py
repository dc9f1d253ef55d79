"""Velocity fields written as a user writes them (no declaration of their time dependence),
shared by the band-evaluation tests of the VOF trackers and the level set."""
import numpy as np

from trackbench import flows


class Swirl(flows.VelocityField):
    """The single vortex reversed with period 1, with its stream function, and nothing declared:
    evaluated afresh at every step; within a run the interface goes out and back over faces
    the band has left."""

    def velocity(self, x, y, t=0.0):
        a = np.cos(np.pi * t)
        return (a * np.sin(np.pi * x) ** 2 * np.sin(2 * np.pi * y), -a * np.sin(2 * np.pi * x) * np.sin(np.pi * y) ** 2)

    def stream_function(self, x, y, t=0.0):
        return np.cos(np.pi * t) * (np.sin(np.pi * x) * np.sin(np.pi * y)) ** 2 / np.pi


class SwirlVelocity(Swirl):
    """The same field given by its velocity alone: face-midpoint values."""

    stream_function = flows.VelocityField.stream_function


def swirl_separable():
    """The same field declared separable (``a(t) u_s``: cos(pi t) times the steady vortex)."""
    return flows.SingleVortex(1.0)
