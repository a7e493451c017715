"""The wheels' actuators: hub motors (through the power system, or ideal torque sources) and the
friction brakes, as one force element.

:class:`Drivetrain` (stage ``actuator``) takes the request the drive request published
(``st.torque_request``, ``st.brake_request``, ``st.braking``) and puts the motor torques on the
wheel spin joints (account ``wheel_work``, the source of the vehicle-side ledger) and the
friction brakes on the wheels:

* with a power system (:mod:`skidsteer_env.power.system`), a brake request is a braking torque
  against each wheel's rotation: the power system regenerates what it can and returns the
  friction share; near standstill (below the regeneration fade) the friction brakes hold the
  full request. The power system's signals are recorded with the motors';
* without one (``power: null``), the requested torques act directly and the friction brakes
  take the brake request.

The friction brakes are PyBullet velocity motors with target speed 0 and the brake torque as
their force limit (an implicit constraint: a locked wheel stays locked without chatter);
:class:`FrictionBrakes` owns their state and books their work (account ``brakes``) after each
step, from the torque PyBullet reports they applied.
"""

from __future__ import annotations

import numpy as np
import pybullet as pb

from skidsteer_env.elements.base import Build, ForceElement
from skidsteer_env.elements.state import SubstepState
from skidsteer_env.kernel import kernel
from skidsteer_env.power.system import PowerSystem
from skidsteer_env.wheels import WHEELS

_RELEASED = np.zeros(WHEELS.count).tobytes()
POWER_SIGNALS = (
    "bus_power_w", "battery_voltage_v", "battery_current_a", "battery_power_w", "soc",
    "battery_temperature_c", "engine_on", "engine_speed_rad_s", "engine_torque_nm",
    "engine_power_w", "fuel_rate_kg_s", "fuel_used_l", "generator_power_w",
)  # fmt: skip


class FrictionBrakes:
    """The six friction brakes: their capacities, the PyBullet motors that realise them, and
    the ledger entry of their work."""

    def __init__(self, client: int, body: int, wheel_joints: list[int]) -> None:
        self.client, self.body, self.joints = client, body, wheel_joints
        self.capacity = np.zeros(WHEELS.count)  # N m, the capacities set last (kept in place)
        self._zeros, self._ones = [0.0] * len(wheel_joints), [1.0] * len(wheel_joints)
        self.account = None
        self.ledger = None
        self.reset()

    def reset(self) -> None:
        self.capacity[:] = -1.0  # none set: the next set() tells PyBullet
        self.set(np.zeros(WHEELS.count))

    @property
    def active(self) -> bool:
        """Some brake has a capacity (bit for bit other than all zeros)."""
        return self.capacity.tobytes() != _RELEASED

    def set(self, capacity: np.ndarray) -> None:
        """Brake torque capacities (N m, >= 0) from now on (a cheap exact comparison first:
        it is called every substep)."""
        if capacity.tobytes() == self.capacity.tobytes():
            return
        self.capacity[:] = capacity
        self.push()

    def push(self) -> None:
        """Tell PyBullet the capacities :attr:`capacity` (velocity motors held at zero speed;
        the arguments by position, as PyBullet's defaults: gain 1, no target positions)."""
        pb.setJointMotorControlArray(
            self.body, self.joints, pb.VELOCITY_CONTROL, self._zeros, self._zeros,
            self.capacity.tolist(), self._ones, self._ones, self.client,
        )  # fmt: skip

    def applied(self, st: SubstepState) -> np.ndarray:
        """Torque (N m) the brakes applied in the last step (zero where they had no capacity:
        PyBullet's reported motor torque means something only then)."""
        return np.where(self.capacity > 0.0, st.brake_torque_applied, 0.0)


class Drivetrain(ForceElement):
    """Motor torques and friction brakes on the wheels (module docstring)."""

    name = "wheel_work"
    stage = "actuator"
    signals = ("wheel_{w}_speed_rad_s", "wheel_{w}_torque_nm", "motor_{w}_speed_rad_s",
               "motor_{w}_torque_nm", "motor_{side}_mean_torque_nm",
               "motor_{side}_mean_speed_rad_s", "brake_power_w")  # fmt: skip

    def __init__(self, cfg, power: PowerSystem | None) -> None:
        self.cfg = cfg
        self.power = power
        self.ratio = cfg.drive.gear_ratio
        self._fade = cfg.power.brakes.regen_fade_start_rad_s if cfg.power else 0.0
        self.torque = np.zeros(WHEELS.count)
        self.brakes: FrictionBrakes | None = None

    def bind(self, build: Build) -> None:
        row = build.loads.joint_torques(build.account(self.name, "source").row)
        self.torque = row[WHEELS.count : 2 * WHEELS.count]  # the spin joints follow the arms
        body = build.body
        self.brakes = FrictionBrakes(body.client, body.body, list(body.wheel_joints))
        self.brake_account = build.account("brakes")
        self.ledger = build.ledger
        self._spin_start = np.zeros(WHEELS.count)
        # [0]: some brake held in the last step (its work is booked after it); [1]: the
        # compiled core step found new capacities (skidsteer_env.core_step)
        self.brake_flags = np.zeros(2, dtype=np.bool_)

    @property
    def _braked(self) -> bool:
        return bool(self.brake_flags[0])

    @_braked.setter
    def _braked(self, value: bool) -> None:
        self.brake_flags[0] = value

    def reset(self) -> None:
        self.brakes.reset()
        if self.power is not None:
            self.power.reset()

    def compute(self, st: SubstepState) -> None:
        request, speed = st.torque_request, st.spin_rate
        if self.power is None:
            self.torque[:] = request
            self.set_brakes(st.brake_request, st)
            return
        brake = st.brake_request
        if st.braking:
            request = request - np.sign(speed) * brake
        out = self.power.step(request, speed, st.dt)
        friction = out.brake_torque_request_nm
        if st.braking:
            slow = np.abs(speed) < self._fade
            friction = np.maximum(friction, np.where(slow, brake, 0.0))
        self.torque[:] = out.wheel_torque_nm
        self.set_brakes(friction, st)

    def set_brakes(self, friction: np.ndarray, st: SubstepState) -> None:
        """The friction brakes' capacities (N m) for this substep, after the motor torques."""
        self.brakes.set(friction)
        st.wheel_torque = self.torque
        self._braked = self.brakes.active
        if self._braked:
            self._spin_start[:] = st.spin_rate

    def after_step(self, st: SubstepState) -> None:
        """Friction brake work of the last step: applied torque times mean wheel spin (the
        compiled core step books it with :func:`brake_work`)."""
        if not self._braked:
            return
        applied = self.brakes.applied(st)
        mean = 0.5 * (self._spin_start + st.spin_rate)
        self.ledger.book(self.brake_account, float(np.dot(applied, mean)) * st.dt)

    def record(self, row: dict[str, float], st: SubstepState) -> None:
        ratio = self.ratio
        for i, w in enumerate(WHEELS.names):
            row[f"wheel_{w}_speed_rad_s"] = st.spin_rate[i]
            row[f"wheel_{w}_torque_nm"] = self.torque[i]
            row[f"motor_{w}_speed_rad_s"] = st.spin_rate[i] * ratio
            row[f"motor_{w}_torque_nm"] = self.torque[i] / ratio
        speed = st.spin_rate.copy()  # (contiguous: np.dot sums a strided view in another order)
        row["brake_power_w"] = -float(np.dot(self.brakes.applied(st), speed))
        if self.power is None:
            _side_means(row)
            return
        p = self.power.signals()
        for i, w in enumerate(WHEELS.names):
            row[f"motor_{w}_torque_nm"] = p["motor_torque_nm"][i]
            row[f"motor_{w}_speed_rad_s"] = p["motor_speed_rad_s"][i]
            row[f"motor_{w}_power_w"] = p["motor_electrical_power_w"][i]
            row[f"motor_{w}_loss_w"] = p["motor_loss_w"][i]
            row[f"motor_{w}_temperature_c"] = p["motor_temperature_c"][i]
        for key in POWER_SIGNALS:
            row[key] = float(p[key])
        _side_means(row)


def _side_means(row: dict[str, float]) -> None:
    """Each side's mean motor torque and speed (the paper's Table 1 gives these)."""
    for side in ("left", "right"):
        names = WHEELS.on_side(side)
        for quantity in ("torque_nm", "speed_rad_s"):
            values = [row[f"motor_{w}_{quantity}"] for w in names]
            row[f"motor_{side}_mean_{quantity}"] = sum(values) / len(values)


@kernel
def brake_work(capacity, applied, spin_start, spin_rate, dt, ledger, row):
    """:meth:`Drivetrain.after_step` compiled: the brakes' work over the last step (J), the
    torque they applied (zero where they had no capacity) times the mean wheel spin, booked
    under ledger ``row`` as :meth:`~skidsteer_env.energy.EnergyLedger.book` books it."""
    power = 0.0  # summed in order, as numpy's dot of six does
    for i in range(capacity.shape[0]):
        torque = applied[i] if capacity[i] > 0.0 else 0.0
        power += torque * (0.5 * (spin_start[i] + spin_rate[i]))
    joules = power * dt
    led = ledger[0]
    led.work[row] += joules
    if joules < 0.0:
        led.negative[row] += joules


@kernel
def brakes_held(friction, capacity, spin_rate, spin_start, flags):
    """:meth:`Drivetrain.set_brakes` compiled, all but the PyBullet call: the friction brakes'
    new capacities ``friction`` into ``capacity`` where they differ from it bit for bit (as
    :meth:`FrictionBrakes.set` compares; ``flags[1]``: then :meth:`FrictionBrakes.push` tells
    PyBullet), ``flags[0]`` whether some brake holds, and then the wheel spin kept for the
    brakes' work."""
    new, old = friction.view(np.int64), capacity.view(np.int64)
    changed, held = False, False
    for i in range(new.shape[0]):
        changed = changed or new[i] != old[i]
        held = held or new[i] != 0
    flags[1] = changed
    if changed:
        for i in range(new.shape[0]):
            capacity[i] = friction[i]
    flags[0] = held
    if held:
        for i in range(spin_rate.shape[0]):
            spin_start[i] = spin_rate[i]
