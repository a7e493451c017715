"""The core force elements' substep as one compiled call: the fast path of the simulator.

A vehicle whose only computing elements are the core ones (tires, suspension, drive request,
drivetrain with or without the power system, air drag) has its per-substep chain run by
:func:`core_kernel`, one numba call instead of one Python call per element and per kernel:

    book the last step (the friction brakes' work, energy.close_step) -> tires ->
    suspension -> wheel-torque request (fixed torques or the per-wheel speed PI) ->
    drivetrain (power system step, brake split; have the brakes' capacities changed?) ->
    air drag -> sum the loads (elements.loads.assemble) -> keep them for the ledger
    (energy.open_step)

The arrays and constants that stay the same from substep to substep go to the kernel packed
(:func:`~skidsteer_env.kernel.pack`), so a call unboxes 9 arguments, not 60. It calls the very
kernels the elements call, in the same order, and writes the same buffers,
so a run is bit for bit the run of the element loop (``tests/test_reference_runs.py``; the
element loop stays the path of every vehicle with an effect that computes). What stays in
Python is what talks to PyBullet or to Python objects: the command (read only when it changes),
the friction brakes' motor settings (:meth:`FrictionBrakes.push`, only when they change), and
the loads' PyBullet calls (their lists written by the assembly).

Where no Python comes between PyBullet's answers and the chain (:meth:`CoreStep.step`), the
substep's read (:func:`~skidsteer_env.query.read_kernel`) runs in the same call first
(:func:`substep_kernel`): one compiled call per substep.
"""

from __future__ import annotations

import math

import numpy as np

from skidsteer_env.elements.base import ForceElement
from skidsteer_env.elements.loads import Loads, assemble
from skidsteer_env.elements.state import SubstepState
from skidsteer_env.energy import EnergyLedger, close_step, open_step
from skidsteer_env.kernel import Direct, Packed, entry_point, kernel, pack
from skidsteer_env.power.kernels import power_step
from skidsteer_env.query import read_kernel
from skidsteer_env.vehicle.aero import AeroDrag, drag_kernel
from skidsteer_env.vehicle.drive import DriveRequest, _speed_pi
from skidsteer_env.vehicle.drivetrain import Drivetrain, brake_work, brakes_held
from skidsteer_env.vehicle.suspension import Suspension, suspension_kernel
from skidsteer_env.vehicle.tire import Tires, tire_kernel
from skidsteer_env.wheels import WHEELS

CORE = (Tires, Suspension, DriveRequest, Drivetrain, AeroDrag)
_PER_STEP = ("compute", "after_step")


class CoreStep:
    """The fused substep of one simulator's core elements (module docstring).

    Build it with :meth:`of`, which returns None where the element loop must run instead (an
    element that computes and is not a core one, or a core element twice)."""

    @classmethod
    def of(
        cls,
        elements: list[ForceElement],
        st: SubstepState,
        loads: Loads,
        ledger: EnergyLedger,
    ) -> CoreStep | None:
        found: dict[type, ForceElement] = {}
        for element in elements:
            kind = type(element)
            if kind in CORE and kind not in found:
                found[kind] = element
            elif any(kind.overrides(m) for m in _PER_STEP):
                return None
        if any(kind not in found for kind in CORE[:4]):
            return None
        if any(kind.overrides("after_step") for kind in found if kind is not Drivetrain):
            return None  # the kernel books the drivetrain's after_step only
        return cls(found, st, loads, ledger)

    def __init__(self, found: dict, st: SubstepState, loads: Loads, ledger: EnergyLedger):
        self.tires: Tires = found[Tires]
        self.suspension: Suspension = found[Suspension]
        self.request: DriveRequest = found[DriveRequest]
        self.drivetrain: Drivetrain = found[Drivetrain]
        self.aero: AeroDrag | None = found.get(AeroDrag)
        self.st, self.loads, self.ledger = st, loads, ledger
        n = WHEELS.count
        self.torque_request = np.zeros(n)  # the request of this substep (st.torque_request)
        self.friction = np.zeros(n)  # friction brake capacities the drivetrain asks for
        self.wanted = np.zeros(n)  # the wheel torques asked of the power system, brakes in
        power = self.drivetrain.power
        self.power_out = np.zeros((2, n))
        self.workspace = power._ws if power is not None else np.zeros(1)
        if self.aero is not None:
            self.aero_k, self.aero_offset = self.aero.k, self.aero.offset
            self.aero_force, self.aero_point = self.aero.force, self.aero.point
        else:
            self.aero_k, self.aero_offset = 0.0, np.zeros(3)
            self.aero_force = self.aero_point = np.zeros((1, 3))
        self._left = self._right = 0.0
        self._speed_mode = False
        self._soil = self._call = None
        self._read: Packed | None = None  # the read's packed arguments of the fused call
        self._fused = Direct(substep_kernel)
        self._fixed = None  # the packed buffers (_buffers)
        self._factors = (math.nan, math.nan)  # the power system's (alpha, decay) of _args
        self._dt = math.nan  # the step they were asked for (they depend on it alone)
        self._args: tuple[tuple, tuple] | None = None  # the kernel's (close off, on) arguments
        self._published = False  # the state's views of the results set (the same from then on)

    def run(self, close: bool) -> None:
        """One substep's computation (the loads written, summed and kept for the ledger);
        ``close``: first book the last step's loads with the present velocities."""
        args = self._prepare(close)
        new_capacities = self._call(*args)  # (drivetrain.brake_flags[1])
        if self._call is core_kernel:
            self._call = entry_point(core_kernel, args)
        self._finish(new_capacities)

    def step(self, pose: int, velocity: int, joint_states: int, read: Packed,
             close: bool) -> bool:  # fmt: skip
        """The read of a substep (:func:`~skidsteer_env.query.read_kernel`: PyBullet's answers
        by their addresses, ``read`` its packed arguments) and :meth:`run`'s computation, in
        one call. True where the read found the soil weights due: the computation has not run,
        and :meth:`run` runs it once they are evaluated."""
        st, request = self.st, self.request
        if (request.command is not request._last or st.dt != self._dt
                or self.tires.soil is not self._soil or read is not self._read):  # fmt: skip
            self._prepare(close)  # something new: new arguments
            if read is not self._read:  # new read arguments, maybe of new types: dispatch again
                self._read, self._fused = read, Direct(substep_kernel)
        code = self._fused.call(pose, velocity, joint_states, read, *self._args[close])
        if code < 0:
            return True
        self._finish(code)
        return False

    def _prepare(self, close: bool) -> tuple:
        """The kernel's arguments for this substep (the command, power-system factors and soil
        tables looked at first: new ones make new arguments)."""
        st, request = self.st, self.request
        if request.command is not request._last:
            self._new_command(st)
        if st.dt != self._dt:  # the power system's factors for this step
            self._dt = st.dt
            power = self.drivetrain.power
            factors = power.motors._factors(st.dt) if power is not None else (0.0, 0.0)
            if factors != self._factors:
                self._factors, self._args = factors, None
        if self.tires.soil is not self._soil:  # new soil tables, a new type: dispatch again
            self._soil, self._call = self.tires.soil, core_kernel
            self._read = None
            self._fixed = pack(self._buffers())
            self._args = None
        if self._args is None:
            self._args = self._arguments(st, *self._factors)
        return self._args[close]

    def _finish(self, new_capacities: bool) -> None:
        """What follows the kernel in Python: the power system's clock, the brakes' PyBullet
        call when their capacities changed, the state's views of the results."""
        power, st = self.drivetrain.power, self.st
        if power is not None:  # (its reset gives it new buffers)
            power._out = self.power_out
            power.time_s += st.dt
        if new_capacities:  # new capacities for the brakes (a PyBullet call)
            self.drivetrain.brakes.push()
        if not self._published:
            self._publish(st)

    def _publish(self, st: SubstepState) -> None:
        """Point the state at the kernel's results: buffers written in place, and no other
        element writes these views where this step runs, so once is enough."""
        st.wheel_torque = self.drivetrain.torque
        st.tire, st.strut = self.tires.out, self.suspension.out
        st.torque_request = self.torque_request
        self._published = True

    def _buffers(self) -> tuple:
        """The kernel's arguments that stay the same from substep to substep (the arrays the
        elements and the state own, and their constants), in :func:`core_chain`'s order; the
        kernel takes them packed (:func:`~skidsteer_env.kernel.pack`), one argument."""
        st, t, s, d, loads = self.st, self.tires, self.suspension, self.request.drive, self.loads
        drivetrain, power = self.drivetrain, self.drivetrain.power
        return (
            self.ledger.record, loads.record, st.joints, st.wheels, st.chassis, st.dt,
            st.ground, t.params, t.soil, t.tread, t.out, t.scratch, t.force, t.point, t.couple,
            st.arm_angle, st.arm_rate, s.params, s.out, s.arm_torque,
            WHEELS.side, st.spin_rate, d.integral, d.kp, d.ki, d.max_torque, self.torque_request,
            power is not None, self.wanted, self.workspace, self.power_out, drivetrain._fade,
            self.friction, drivetrain.torque, drivetrain.brakes.capacity,
            st.brake_torque_applied, drivetrain._spin_start, drivetrain.brake_flags,
            drivetrain.brake_account.row,
            self.aero is not None, self.aero_k, self.aero_offset, self.aero_force,
            self.aero_point,
            loads.arm_joint, loads.spin_joint, loads.couple_parent, loads.parent_wheel,
            loads.joint_total, loads.parent_total, loads.parent_couple, loads.pairs, loads.lists,
        )  # fmt: skip

    def _arguments(self, st: SubstepState, alpha: float, decay: float) -> tuple[tuple, tuple]:
        """:func:`core_kernel`'s arguments for this command, soil and power-system factors, with
        ``close`` off and on (made again only when one of them changes)."""
        rest = (st.braking, st.brake_request, alpha, decay, self._speed_mode, self._left,
                self._right, self._fixed)  # fmt: skip
        return (False, *rest), (True, *rest)

    def _new_command(self, st: SubstepState) -> None:
        """The request's view of a new command: its brakes, and its torques or speed targets."""
        request = self.request
        self._args = None
        fixed = request.take_command(st)
        self._speed_mode = fixed is None
        if fixed is None:
            left, right = request.command.side_speed
            self._left, self._right = float(left), float(right)  # the kernel's argument types
        else:
            self.torque_request[:] = fixed


@kernel
def core_kernel(close, braking, brake, alpha, decay, speed_mode, left, right, fixed):
    """:func:`core_chain` with the arguments that stay the same packed in ``fixed``
    (:meth:`CoreStep._buffers`): one argument to unbox at each call instead of 52. True if
    the friction brakes' capacities changed (``brake_flags[1]``)."""
    return core_chain(close, braking, brake, alpha, decay, speed_mode, left, right, *fixed.values)


@kernel
def substep_kernel(pose, velocity, joint_states, read, close, braking, brake, alpha, decay,
                   speed_mode, left, right, fixed):  # fmt: skip
    """:func:`~skidsteer_env.query.read_kernel` (its arguments after PyBullet's answers packed
    in ``read``), then :func:`core_kernel`: a substep's read and computation in one call. -1
    where the soil weights are due first (the computation has not run), else 1 if the friction
    brakes' capacities changed, 0 if not."""
    if read_kernel(pose, velocity, joint_states, *read.values):
        return -1
    return 1 if core_chain(close, braking, brake, alpha, decay, speed_mode, left, right,
                           *fixed.values) else 0  # fmt: skip


@kernel
def core_chain(
    close, braking, brake, alpha, decay, speed_mode, left, right,
    ledger, loads, joints, wheels, chassis, dt,
    ground, t_params, soil, tread, t_out, t_scratch, t_force, t_point, t_couple,
    arm_angle, arm_rate, s_params, s_out, arm_torque,
    side, spin_rate, integral, kp, ki, limit, torque_request,
    has_power, wanted, ws, power_out, fade, friction, torque,
    capacity, brake_applied, spin_start, brake_flags, brake_row,
    has_aero, aero_k, aero_offset, aero_force, aero_point,
    arm_joint, spin_joint, couple_parent, parent_wheel, joint_total, parent_total, parent_couple,
    pairs, lists,
):  # fmt: skip
    """The core chain of one substep (module docstring), in the element loop's order; the
    torques asked of the power system go to the buffer ``wanted`` (6,), N m at the wheels.
    True if the friction brakes' capacities changed (``brake_flags[1]``)."""
    if close:
        if brake_flags[0]:  # (Drivetrain.after_step, before the loads' booking)
            brake_work(capacity, brake_applied, spin_start, spin_rate, dt, ledger, brake_row)
        close_step(ledger, loads, joints, wheels, chassis, dt)
    tire_kernel(wheels, ground, t_params, soil, tread, t_out, t_scratch, t_force, t_point,
                t_couple, dt)  # fmt: skip
    suspension_kernel(arm_angle, arm_rate, s_params, s_out, arm_torque)
    if speed_mode:
        _speed_pi(left, right, side, spin_rate, integral, kp, ki, limit, dt, torque_request)
    n = torque.shape[0]
    if has_power:
        for i in range(n):
            wanted[i] = torque_request[i]
            if braking:  # a braking torque against each wheel's rotation
                wanted[i] = torque_request[i] - _sign(spin_rate[i]) * brake[i]
        power_step(wanted, spin_rate, ws, power_out, dt, alpha, decay)
        for i in range(n):
            f = power_out[1, i]
            if braking:  # near standstill the friction brakes hold the whole request
                floor = brake[i] if abs(spin_rate[i]) < fade else 0.0
                f = f if f >= floor else floor
            friction[i] = f
            torque[i] = power_out[0, i]
    else:
        for i in range(n):
            friction[i] = brake[i]
            torque[i] = torque_request[i]
    brakes_held(friction, capacity, spin_rate, spin_start, brake_flags)
    if has_aero:
        drag_kernel(chassis, aero_k, aero_offset, aero_force, aero_point)
    assemble(loads, arm_joint, spin_joint, couple_parent, parent_wheel, wheels, joint_total,
             parent_total, parent_couple, pairs, lists)  # fmt: skip
    open_step(ledger, loads, joints, wheels, chassis)
    return brake_flags[1]


@kernel
def _sign(x):
    """numpy's sign of a float: +0.0 at either zero, NaN at NaN."""
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return x if x != x else 0.0
