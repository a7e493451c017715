"""A first-order lag of the wheel torque response: the torque request reaches the actuators as
T' with tau dT'/dt = T - T', integrated exactly over each step (T' <- T + (T' - T) e^(-dt/tau)),
a slow torque loop, CAN latency or a motor drive's rate limiter. The lag acts on the request, so
the power system delivers (and books) the lagged torque. Field-oriented induction drives answer
in 5-20 ms; whole traction control loops in 50-300 ms (Bose, Modern Power Electronics and AC
Drives)."""

from __future__ import annotations

import math

import numpy as np

from skidsteer_env.config.base import Section
from skidsteer_env.effects import Effect, Size, param, register
from skidsteer_env.kernel import kernel
from skidsteer_env.wheels import WHEELS


@register
class TorqueLag(Effect):
    id = "torque_lag"
    description = "first-order lag of the wheel torque response"
    stage = "request"
    sizes = (Size("time_constant_s", 0.001, 0.001, 2.0, log=True),)

    class Params(Section):
        time_constant_s: float = param(0.1, 0.001, 2.0, "s", "lag time constant")

    def __init__(self, params, cfg):
        super().__init__(params, cfg)
        self.lagged = np.zeros(WHEELS.count)
        self._decay = -1.0

    def reset(self):
        self.lagged[:] = 0.0

    def compute(self, st):
        if self._decay < 0.0:
            self._decay = math.exp(-st.dt / self.params.time_constant_s)
        lag(st.torque_request, self._decay, self.lagged)
        st.torque_request = self.lagged


@kernel
def lag(request, decay, lagged):
    """``lagged`` <- request + (lagged - request) decay, per wheel (the exact step)."""
    for i in range(request.shape[0]):
        lagged[i] = request[i] + (lagged[i] - request[i]) * decay
