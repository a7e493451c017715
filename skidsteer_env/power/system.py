"""The series hybrid-electric power system: motors, hub gears, DC bus, battery, genset, brakes.

One :meth:`PowerSystem.step` per physics substep, vectorised over the motors:

1. Wheel torque requests (N*m, at the wheel, after the gear) are split. A request opposing the
   wheel's rotation (``T * w < 0``) is a *braking* request: the fraction ``f(|w|)`` (1 above
   ``brakes.regen_fade_end_rad_s``, 0 below ``regen_fade_start_rad_s``, linear between) goes to
   the motor as regenerative torque, the rest is left to the friction brakes. Any other request
   (same sign as the speed, or at standstill) is a *drive* request, all motor.
2. Motor torques = the motor-side equivalents (through the gear, efficiency in the direction of
   power flow), clipped to the motor envelope, passed through the current-loop lag.
3. DC bus: sum of motor electrical powers (losses included) = battery terminal power + genset
   electrical power. The genset power comes from the power manager (ramped command, start/stop).
4. Battery limits (:meth:`Battery.max_discharge_power_w` / ``max_charge_power_w``; the power
   manager may leave the traction only a share of the discharge limit, near the bottom of its
   SOC band): if the bus would over-discharge the battery, the torques of the motors drawing
   power are scaled down together (the genset output counts as available); if it would
   over-charge it, the
   regenerating motors' torques are scaled down (regeneration gets what the battery can absorb
   minus what the genset delivers) and, if that is not enough, the genset output is curtailed.
5. Returned: the wheel torques the motors deliver and, per wheel, the friction brake torque
   (magnitude) still needed so that motor + friction torque equals the braking request:
   ``|T_req| + sign(w) * T_wheel`` (>= 0, capped at ``brakes.max_torque_nm``); zero for drive
   requests.

Energy ledger (J internally, kWh out): fuel chemical (LHV) + battery chemical (OCV * I) =
shaft work at the wheels + motor, gear, battery, engine, generator losses + energy stored in the
genset inertia. It closes to rounding because each loss is booked as the difference of the powers
on either side of its component, all taken at the same step values.

Implementation: the whole step is one compiled kernel (:func:`.kernels.power_step`) over a flat
workspace that holds the motor tables and per-motor rows, the ledger, and the parameter and state
arrays of the battery, genset, engine, generator and power manager (the components' own arrays
become views of it, so their attributes and methods keep working between steps).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from skidsteer_env.config.power import PowerConfig
from skidsteer_env.power import kernels as k
from skidsteer_env.power.battery import Battery
from skidsteer_env.power.gear import HubGear
from skidsteer_env.power.generator import Genset
from skidsteer_env.power.management import PowerManager
from skidsteer_env.power.motor import TractionMotors

J_PER_KWH = 3.6e6
_F64 = np.dtype(np.float64)


@dataclass
class PowerStep:
    """Result of one step, shapes (n_motors,), N*m at the wheel."""

    wheel_torque_nm: np.ndarray
    brake_torque_request_nm: np.ndarray


class PowerSystem:
    """Series hybrid power system for ``n_motors`` wheels (order LF LM LR RF RM RR)."""

    def __init__(
        self,
        cfg: PowerConfig,
        n_motors: int = 6,
        gear_ratio: float | None = None,
        brake_max_torque_nm: float | None = None,
    ) -> None:
        """``gear_ratio`` and ``brake_max_torque_nm`` supply what ``cfg`` leaves null (the
        vehicle's ``drive`` section owns them)."""
        self.cfg = cfg
        self.n = int(n_motors)
        self.gear = HubGear(cfg.gear, gear_ratio)
        self.motors = TractionMotors(cfg.motor, self.n)
        self.battery = Battery(cfg.battery)
        self.genset = Genset(cfg.engine, cfg.generator)
        self.manager = PowerManager(
            cfg.management,
            self.genset.peak_power_w,
            self.genset.best_power_w,
            self.battery.energy_per_soc_j(cfg.management.target_soc),
        )
        b = cfg.brakes
        self._fade0 = b.regen_fade_start_rad_s
        self._fade_inv = 1.0 / (b.regen_fade_end_rad_s - b.regen_fade_start_rad_s)
        self._brake_max = b.max_torque_nm if brake_max_torque_nm is None else brake_max_torque_nm
        if self._brake_max is None:
            raise ValueError("friction brake capacity not set (brakes.max_torque_nm)")
        self.reflected_inertia_kg_m2 = self.motors.reflected_inertia_kg_m2(self.gear.ratio)
        self._shape = (self.n,)
        self._build_workspace()
        self.reset()

    def _build_workspace(self) -> None:
        """Lay out the kernel workspace (kernels.H_*, L_*, R_*) and adopt the components' arrays."""
        m, gear = self.motors, self.gear
        th = m.cfg.thermal
        xs, ys = m.loss_map.speed, m.loss_map.torque
        coef = m.loss_map.cell_coefficients().ravel()  # (cells, 4) row-major
        head = np.zeros(k.H_SIZE)
        head[k.H_RATIO] = gear.ratio
        head[k.H_FADE0] = self._fade0
        head[k.H_FADE_INV] = self._fade_inv
        head[k.H_K_REGEN] = 1.0 / gear.reverse_factor  # motor torque per wheel torque
        head[k.H_K_DRIVE] = 1.0 / gear.forward_factor
        head[k.H_FWD] = gear.forward_factor
        head[k.H_REV] = gear.reverse_factor
        head[k.H_BRAKE_MAX] = self._brake_max
        head[k.H_MOTOR : k.H_MOTOR + k.MOT_SIZE] = m._a
        head[k.H_AMBIENT] = th.ambient_c
        head[k.H_R_TH] = th.thermal_resistance_k_per_w
        head[k.H_THERMAL] = 1.0 if m._thermal else 0.0
        head[k.H_N] = self.n
        head[k.H_NX], head[k.H_NY] = len(xs), len(ys)
        head[k.H_XS] = k.H_SIZE
        head[k.H_YS] = head[k.H_XS] + len(xs)
        head[k.H_COEF] = head[k.H_YS] + len(ys)
        head[k.H_ROWS] = o_rows = int(head[k.H_COEF]) + len(coef)
        parts = [head, xs, ys, coef, np.zeros(k.N_ROWS * self.n)]
        size = o_rows + k.N_ROWS * self.n
        for slot, owner in self._owners():  # offset and length of each component array
            head[slot], head[slot + 1] = size, len(owner._a)
            size += len(owner._a)
            parts.append(owner._a)
        self._ws = np.concatenate(parts)
        self._adopt()

    def _owners(self) -> tuple:
        """(workspace header slot, component) of the components whose arrays it holds."""
        return (
            (k.H_O_BAT, self.battery),
            (k.H_O_GENSET, self.genset),
            (k.H_O_ENGINE, self.genset.engine),
            (k.H_O_GEN, self.genset.generator),
            (k.H_O_MAN, self.manager),
        )

    def _adopt(self) -> None:
        """Make the components' arrays and the motor state views of the workspace."""
        ws = self._ws
        for slot, owner in self._owners():
            o, n = int(ws[slot]), int(ws[slot + 1])
            owner._a = ws[o : o + n]
        o = int(ws[k.H_ROWS])
        self._rows = ws[o : o + k.N_ROWS * self.n].reshape(k.N_ROWS, self.n)
        self.motors._a = ws[k.H_MOTOR : k.H_MOTOR + k.MOT_SIZE]
        self.motors.temperature_c = self._rows[k.R_TEMP]  # the kernel advances them in place
        self.motors.torque = self._rows[k.R_LAG]

    def __setstate__(self, state: dict) -> None:
        """Unpickled or deep-copied: the views into the workspace are copies; link them again."""
        self.__dict__.update(state)
        self._adopt()

    # -- state -------------------------------------------------------------------------------

    def reset(self, soc: float | None = None, temperature_c: float | None = None) -> None:
        """Battery SOC (default config) and battery + motor temperature (default ambient)."""
        self.battery.reset(soc, temperature_c)
        self.genset.reset()
        self.manager.reset()
        ws, motors = self._ws, self.motors
        self._rows[:] = 0.0
        motors.reset(temperature_c)  # the lag and temperature rows
        hot = motors._thermal and max(motors.temperature_c.tolist()) > ws[k.H_DERATE_START]
        ws[k.H_HOT] = 1.0 if hot else 0.0
        ws[k.L_P_BUS : k.H_SIZE] = 0.0  # the step's powers and the ledger
        self._out = np.zeros((2, self.n))  # wheel torque, friction brake request
        self._brake_power = self._brakes_j = 0.0
        self.time_s = 0.0

    # -- the step ----------------------------------------------------------------------------

    def step(
        self, torque_request_wheel_nm: np.ndarray, wheel_speed_rad_s: np.ndarray, dt: float
    ) -> PowerStep:
        """Advance by ``dt`` (s) for wheel torque requests (N*m) at wheel speeds (rad/s), (n,)."""
        if not dt > 0.0:
            raise ValueError(f"dt must be > 0, got {dt!r}")
        t_req, w_w = torque_request_wheel_nm, wheel_speed_rad_s
        if not (type(t_req) is np.ndarray and t_req.dtype is _F64 and t_req.shape == self._shape):
            t_req = self._vector(t_req)
        if not (type(w_w) is np.ndarray and w_w.dtype is _F64 and w_w.shape == self._shape):
            w_w = self._vector(w_w)
        alpha, decay = self.motors._factors(dt)
        out = np.empty((2, self.n))  # new arrays each step: callers may keep the last ones
        k.power_step(t_req, w_w, self._ws, out, float(dt), alpha, decay)
        self._out = out
        self.time_s += dt
        return PowerStep(out[0], out[1])

    def _vector(self, x: np.ndarray) -> np.ndarray:
        """``x`` as a float64 array of shape (n,) (broadcast if need be)."""
        x = np.asarray(x, dtype=float)
        if x.shape != self._shape:
            x = np.ascontiguousarray(np.broadcast_to(x, self._shape))
        return x

    # -- reporting ---------------------------------------------------------------------------

    def record_brake_power(self, brake_power_w: float, dt: float) -> None:
        """Friction brake heat (W, >= 0) reported by the simulator, for the ledger."""
        self._brake_power = float(brake_power_w)
        self._brakes_j += float(brake_power_w) * dt

    @property
    def bus_power_w(self) -> float:
        """Electrical power the motors drew from the bus in the last step, W (< 0: regen)."""
        return self._ws.item(k.L_P_BUS)

    def signals(self) -> dict[str, float | np.ndarray]:
        """Last-step values: per-motor arrays (n,) and scalars, SI units in the names."""
        bat, gen, eng = self.battery, self.genset, self.genset.engine
        rows, ws = self._rows, self._ws
        p_dis, p_chg = k.battery_power_limits(bat._a)
        return {
            "motor_torque_nm": rows[k.R_TM].copy(),
            "motor_speed_rad_s": rows[k.R_WM].copy(),
            "motor_electrical_power_w": rows[k.R_PE].copy(),
            "motor_loss_w": rows[k.R_LOSS].copy(),
            "motor_temperature_c": rows[k.R_TEMP].copy(),
            "wheel_torque_nm": self._out[0].copy(),
            "bus_power_w": ws.item(k.L_P_BUS),
            "battery_voltage_v": bat.voltage_v,
            "battery_ocv_v": bat.ocv_v,
            "battery_current_a": bat.current_a,
            "battery_power_w": bat.power_w,
            "battery_heat_w": bat.heat_w,
            "soc": bat.soc,
            "battery_temperature_c": bat.temperature_c,
            "battery_max_discharge_power_w": p_dis,
            "battery_max_charge_power_w": p_chg,
            "engine_on": float(self.manager.on),
            "engine_running": float(gen.running),
            "engine_speed_rad_s": eng.speed_rad_s,
            "engine_torque_nm": eng.torque_nm,
            "engine_power_w": eng.power_w,
            "fuel_rate_kg_s": eng.fuel_rate_kg_s,
            "fuel_used_kg": eng.fuel_used_kg,
            "fuel_used_l": eng.fuel_used_l,
            "generator_torque_nm": gen.torque_gen,
            "generator_power_w": ws.item(k.L_P_GEN),
            "genset_power_command_w": ws.item(k.L_P_CMD),
            "brake_power_w": self._brake_power,
        }

    def energy(self) -> dict:
        """Energy ledger since reset (kWh) and its closure error (% of the gross energy in)."""
        bat, gen, eng, ws = self.battery, self.genset, self.genset.engine, self._ws
        shaft_j, bat_out_j, shaft_in_j = (
            ws.item(k.L_SHAFT_J),
            ws.item(k.L_BAT_OUT_J),
            ws.item(k.L_SHAFT_IN_J),
        )
        losses = {
            "motor": ws.item(k.L_MOTOR_LOSS_J),
            "gear": ws.item(k.L_GEAR_LOSS_J),
            "battery": bat.loss_j,
            "engine": eng.loss_j,
            "generator": gen.generator_loss_j,
        }
        stored = gen.stored_j
        residual = eng.fuel_j + bat.chemical_j - shaft_j - sum(losses.values()) - stored
        gross_in = eng.fuel_j + bat_out_j + shaft_in_j
        err = 100.0 * residual / gross_in if gross_in > 0.0 else 0.0
        losses["brakes"] = self._brakes_j
        c = 1.0 / J_PER_KWH
        return {
            "fuel_kwh": eng.fuel_j * c,
            "battery_kwh": bat.chemical_j * c,
            "battery_out_kwh": bat_out_j * c,
            "shaft_work_kwh": shaft_j * c,
            "losses_kwh": {name: v * c for name, v in losses.items()},
            "stored_kwh": {"genset_inertia": stored * c},
            "balance_error_pct": err,
        }
