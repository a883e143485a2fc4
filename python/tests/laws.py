"""The paper's law (6) written in NumPy, as a user would: what the tests fly
against the built-in law."""

import numpy as np


class EnclosingLaw:
    """u_i = K_i (q_N - q_i + R c_i), with the sidestep skew u += w_i x u
    when avoidance sets one (Aranda et al., law (6); R from the observation,
    the rotation the simulation solved for this update). Exposes its gain K
    so gain modulation can schedule it."""

    name = "numpy_enclosing"

    def __init__(self, gain: float = 1.0):
        self.nominal_gain = gain
        self.calls = 0

    def commands(self, obs):
        self.calls += 1
        r, c = obs.rotation, obs.offsets
        # R c_i row by row in nalgebra's order (column by column), so the
        # sums round as the Rust law's do.
        rc = r[:, 0] * c[:, 0:1] + r[:, 1] * c[:, 1:2] + r[:, 2] * c[:, 2:3]
        u = obs.gains[:, None] * ((obs.target - obs.positions) + rc)
        w = obs.skews
        turning = np.any(w != 0.0, axis=1)
        u[turning] = u[turning] + np.cross(w[turning], u[turning])
        return u
