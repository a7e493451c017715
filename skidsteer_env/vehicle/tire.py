"""Pneumatic tire contact on a terrain surface: geometry, normal force, slip, tread dynamics.

Per wheel (vectorised over six), with the terrain locally planar under the wheel centre (the
plane under the centre, or with ``tire.contact: envelope`` the effective plane of the profile
under the whole wheel, :mod:`skidsteer_env.vehicle.envelope`, both given in the ground record):
- a wide tire, not a disc: the tread is a cylinder of radius R and width w about the axle a. At
  camber (|a.n| = sin gamma) its penetration varies linearly across the width,
  delta(y) = delta_c + y sin gamma for y in [-w/2, w/2], with delta_c = R cos gamma - d at the
  centre plane (d the centre's distance to the ground plane along its normal n). The radial
  spring acts over the width (k_z per unit width k_z / w), so the deflection that loads the tire
  is the width-mean of the positive penetration, dz = delta_c with the whole width in contact
  (|delta_c| >= t = (w/2) sin gamma) and (delta_c + t)^2 / (4 t) on the edge alone; the force acts
  at the centroid of the penetration, shifted across the tread towards the lower edge
  (w^2 sin gamma / (12 delta_c) with the whole width down, the Rill/Chrono overturning moment
  M_x = -k_z w^2 gamma / 12; 2/3 along the loaded strip on the edge). A thin disc (w -> 0) gives
  back dz = R cos gamma - d; at 15 deg roll a 0.35 m wide tire reaches 4.5 cm further down on its
  lower edge, more than its static deflection;
- normal force Fz = k_z dz + c_z dz/dt, never pulling (paper Sec. 2.3: from tire deflection with
  tire stiffness and damping); contact patch length L_cp = 2 sqrt(2 R dz - dz^2);
- contact frame e_x = a x n / |a x n| (forward), e_y = n x e_x; equivalent contact point P at the
  bottom of the wheel shifted by dLx (rolling-resistance lever, so that F_z at P gives the
  moment -f_r F_z r about the axle) and dLy (the tread's lateral deflection). The lever's
  coefficient is the hard ground's for the hard share of the contact and the tire's own
  ``rolling_resistance`` (its flexing loss, what it has on the reference surface) for the soft
  share: the soil model (terramechanics) books only the soil's compaction and bulldozing and
  neglects the tire's flexing, which Wong (Theory of Ground Vehicles, pneumatic tires on
  deformable terrain: motion resistance = compaction + bulldozing + tire flexing) adds; the
  tire deflects on soil by the same radial spring as on a road, so its flexing coefficient is
  the same;
- slip as the paper defines it, the negative of the contact-point sliding speed over the wheel
  speed, with Rill's regularised denominator: s_x = -(v_x - r_D Omega)/(r_D |Omega| + v_N),
  s_y = -v_y/(r_D |Omega| + v_N), r_D = R - dz/3 the dynamic rolling radius (Rill, TMeasy);
- first-order tread dynamics (Rill, Road Vehicle Dynamics, ch. 3.10): tread deflections x_e, y_e
  with stiffness c and damping d; F = c x_e + d dx_e/dt equals the steady-state force k s of the
  force-slip curve (k its secant), which gives dx_e/dt = -lam (x_e - x_ss) with
  lam = c/(d + k/v_den) and x_ss = k s/c. It is integrated exactly over the step (exp(-lam dt)),
  so it is stable at any speed, and a parked vehicle is held by the tread spring (its creep speed
  is F v_N / k, micrometres per second) rather than by a stiff slip damper.

As a force element (:class:`Tires`, account ``tires``) the six contact forces are point forces
on the wheels at their contact points and the soil's resisting moment about each axle (0 on
hard ground) a wheel couple. The kernel reads and writes named records: :data:`TIRE_PARAMS`
(one tire's parameters and force-slip features), the wheel and ground records of the substep
state, the tread state :data:`TREAD`, the results :data:`TIRE_OUT` and its own work space
:data:`TIRE_SCRATCH` (kept apart from the results).
"""

from __future__ import annotations

import math

import numpy as np

from skidsteer_env.config.vehicle import TireConfig
from skidsteer_env.elements.base import Build, ForceElement
from skidsteer_env.elements.state import SubstepState
from skidsteer_env.kernel import kernel
from skidsteer_env.terrain.soil_table import soil_forces_at, vertical_at
from skidsteer_env.vehicle.force_slip import feature_table, secant_coefficient
from skidsteer_env.wheels import WHEELS

ROLLING_SPEED_EPS = 0.1  # m/s: rolling resistance fades in over this rolling speed
SOIL_FADE_SPEED = 0.3  # m/s: soil motion resistance fades in over this travel speed


def _placeholder(*shape: int) -> np.ndarray:
    """Zeros, read-only like a SoilTableSet's arrays: one type for the kernels whatever the
    ground (each type is a compile of the tire and core kernels, ~30 s on a fresh cache)."""
    out = np.zeros(shape)
    out.setflags(write=False)
    return out


# Placeholder soil tables (typed like a SoilTableSet's) for hard-ground-only terrains.
_NO_SOIL = (
    _placeholder(2),
    _placeholder(2),
    _placeholder(2),
    _placeholder(1, 2, 2, 2, 5),
    _placeholder(1, 2),
    _placeholder(1, 2, 3),
)
F8 = np.float64
TIRE_PARAMS = np.dtype(
    [
        ("radius", F8),  # undeformed radius R, m
        ("width", F8),  # tread width w, m (camber contact of a wide tire)
        ("kz", F8),  # radial stiffness, N/m
        ("cz", F8),  # radial damping, N s/m
        ("cx", F8),  # longitudinal tread stiffness, N/m
        ("dx", F8),  # ... damping, N s/m
        ("cy", F8),  # lateral tread stiffness, N/m
        ("dy", F8),  # ... damping, N s/m
        ("v_floor", F8),  # v_N of the slip denominator, m/s
        ("p_n", F8),  # nominal load of the force-slip features, N
        ("v_rolling", F8),  # rolling resistance fade-in speed, m/s
        ("rolling", F8),  # the tire's own rolling resistance (flexing) coefficient, -
        ("lon", F8, (5, 2)),  # longitudinal features at p_n, 2 p_n (force_slip.FEATURES)
        ("lat", F8, (5, 2)),  # lateral features
    ]
)
TREAD = np.dtype([("x", F8), ("y", F8)])  # tread deflections x_e, y_e, m
TIRE_OUT = np.dtype(
    [
        ("fx", F8),  # longitudinal force on the wheel, contact frame, N
        ("fy", F8),  # lateral force, N
        ("fz", F8),  # normal force, N
        ("slip_x", F8),  # longitudinal slip (-)
        ("slip_y", F8),  # lateral slip (-)
        ("deflection", F8),  # radial deflection dz, m
        ("patch_length", F8),  # contact patch length L_cp, m
        ("spin", F8),  # wheel spin about its axle (absolute), rad/s
        ("stiffness", F8),  # secant stiffness of the longitudinal force-slip relation, N
        ("ground_power", F8),  # power of the ground force and soil moment on the wheel, W
        ("spring_energy", F8),  # elastic energy held in the tire, J
        ("sinkage", F8),  # rut depth below the undisturbed soil, m
        ("moment", F8),  # soil moment about the axle beyond that of the forces, N m
        ("lever", F8),  # distance from the wheel centre to the contact plane, m
        ("roll_speed", F8),  # rolling speed spin x dynamic radius, m/s
    ]
)
TIRE_SCRATCH = np.dtype(
    [
        ("d", F8),
        ("dz", F8),
        ("offset", F8),  # centroid of the penetration across the tread, along e_y, m
        ("energy_dz2", F8),  # width-mean of the squared penetration, m^2
        ("spin", F8),
        ("ex", F8, 3),
        ("ey", F8, 3),
        ("v_n", F8),
        ("v_x", F8),
        ("v_y", F8),
        ("roll_speed", F8),
        ("soil_slip", F8),
        ("slip_angle", F8),
        ("direction", F8),
        ("load", F8),  # soft soil: normal load for the penetration, N
        ("static_sinkage", F8),
        ("soft_deflection", F8),
        ("thrust", F8),
        ("resistance", F8),
        ("lateral", F8),
        ("torque", F8),
        ("thrust0", F8),  # zero-slip thrust
    ]
)


def tire_params(cfg: TireConfig) -> np.ndarray:
    """The :data:`TIRE_PARAMS` record of a tire configuration."""
    p = np.zeros(1, dtype=TIRE_PARAMS)
    fs = cfg.force_slip
    values = {
        "radius": cfg.radius,
        "width": cfg.width,
        "kz": cfg.radial_stiffness,
        "cz": cfg.radial_damping,
        "cx": cfg.longitudinal_stiffness,
        "dx": cfg.longitudinal_damping,
        "cy": cfg.lateral_stiffness,
        "dy": cfg.lateral_damping,
        "v_floor": cfg.slip_speed_floor,
        "p_n": fs.nominal_load,
        "v_rolling": ROLLING_SPEED_EPS,
        "rolling": cfg.rolling_resistance,
        "lon": feature_table(fs.longitudinal.nominal, fs.longitudinal.double),
        "lat": feature_table(fs.lateral.nominal, fs.lateral.double),
    }
    for key, value in values.items():
        p[key] = value
    return p


class Tires(ForceElement):
    """The six tires of one configuration with their tread states (account ``tires``)."""

    name = "tires"
    stage = "contact"
    signals = (
        "wheel_{w}_fz_n", "wheel_{w}_fx_n", "wheel_{w}_fy_n", "wheel_{w}_slip",
        "wheel_{w}_slip_lat", "wheel_{w}_deflection_m", "wheel_{w}_sinkage_m",
    )  # fmt: skip

    def __init__(self, cfg: TireConfig, n: int = WHEELS.count) -> None:
        self.cfg = cfg
        self.params = tire_params(cfg)
        self.tread = np.zeros(n, dtype=TREAD)
        self.out = np.zeros(n, dtype=TIRE_OUT)
        self.scratch = np.zeros(n, dtype=TIRE_SCRATCH)
        self.soil = _NO_SOIL
        self.view = self.out.view(np.recarray)  # out.fz etc. for readers
        self.fz = self.out["fz"]  # the normal loads, N (a view)
        self.force = self.point = self.couple = None

    def bind(self, build: Build) -> None:
        row = build.account(self.name).row
        self.force, self.point = build.loads.point_forces(row, range(WHEELS.count))
        self.couple = build.loads.wheel_couples(row)

    def set_soil_tables(self, tables) -> None:
        """Soft-soil forces from a :class:`~skidsteer_env.terrain.soil_table.SoilTableSet`."""
        self.soil = (
            tables.load_axis_n,
            tables.slip_axis,
            tables.slip_angle_axis_rad,
            tables.forces_table,
            tables.penetration_m,
            tables.vertical_table,
        )

    def reset(self) -> None:
        """Relax the tread deflections."""
        self.tread["x"] = 0.0
        self.tread["y"] = 0.0

    def compute(self, st: SubstepState) -> None:
        """Contact forces for the substep's wheels and ground; advances the tread states."""
        tire_kernel(st.wheels, st.ground, self.params, self.soil, self.tread, self.out,
                    self.scratch, self.force, self.point, self.couple, st.dt)  # fmt: skip
        st.tire = self.out

    def stored_energy(self, st: SubstepState) -> dict[str, float]:
        """Elastic energy (J) in the tires in the present state: a zero-step evaluation (the
        tread states stay; the outputs become those of the present state, and the next
        substep computes its own)."""
        tire_kernel(st.wheels, st.ground, self.params, self.soil, self.tread, self.out,
                    self.scratch, self.force, self.point, self.couple, 0.0)  # fmt: skip
        return {self.name: float(self.out["spring_energy"].sum())}

    def record(self, row: dict[str, float], st: SubstepState) -> None:
        o = self.out
        for i, w in enumerate(WHEELS.names):
            row[f"wheel_{w}_fz_n"] = o["fz"][i]
            row[f"wheel_{w}_fx_n"] = o["fx"][i]
            row[f"wheel_{w}_fy_n"] = o["fy"][i]
            row[f"wheel_{w}_slip"] = o["slip_x"][i]
            row[f"wheel_{w}_slip_lat"] = o["slip_y"][i]
            row[f"wheel_{w}_deflection_m"] = o["deflection"][i]
            row[f"wheel_{w}_sinkage_m"] = o["sinkage"][i]


@kernel
def tire_kernel(wheels, ground, params, soil, tread, out, scratch, force, point, couple, dt):
    """The per-substep tire computation (see module docstring), over all wheels.

    ``wheels`` and ``ground`` are the substep's wheel and ground records (``ground.soft`` the
    share of deformable soil under each wheel, 0 on hard ground only, of soil
    ``ground.soil_index`` in ``soil``, a tuple of the SoilTableSet arrays: load, slip and angle
    axes, force table, penetration axes, vertical table); ``params`` a :data:`TIRE_PARAMS`
    record. Writes ``out`` (:data:`TIRE_OUT`), the world contact forces ``force`` (N, 3) at the
    points ``point`` (N, 3) and the soil moments ``couple`` (N,); advances ``tread`` by ``dt``.
    """
    p = params[0]
    radius, kz, cz, cx, dx, cy, dy = p.radius, p.kz, p.cz, p.cx, p.dx, p.cy, p.dy
    v_floor, p_n, v_rr = p.v_floor, p.p_n, p.v_rolling
    n_wheels = wheels.shape[0]
    any_soft = False
    for i in range(n_wheels):
        w, g, row = wheels[i], ground[i], scratch[i]
        ax, ay, az = w.axle[0], w.axle[1], w.axle[2]
        nx, ny, nz = g.normal[0], g.normal[1], g.normal[2]
        d = (w.centre[2] - g.height) * nz
        an = nx * ax + ny * ay + nz * az
        dz, offset, dz2 = _wide_contact(radius * math.sqrt(max(1.0 - an * an, 0.0)) - d,
                                        0.5 * p.width * abs(an), p.width)  # fmt: skip
        # the lower edge is on the side of -sign(a.n) a, i.e. along -sign(a.n) e_y
        row.offset = -offset if an > 0.0 else offset
        row.energy_dz2 = dz2
        # the contact geometry holds while the axle is above the surface: a wheel sunk deeper
        # (very soft soil) keeps the geometry of an axle at 10% of the radius
        d = max(d, 0.1 * radius)
        # e_x = a x n / |a x n|, e_y = n x e_x
        ex0, ex1, ex2 = ay * nz - az * ny, az * nx - ax * nz, ax * ny - ay * nx
        norm = math.sqrt(ex0 * ex0 + ex1 * ex1 + ex2 * ex2)
        ex0, ex1, ex2 = ex0 / norm, ex1 / norm, ex2 / norm
        ey0, ey1, ey2 = ny * ex2 - nz * ex1, nz * ex0 - nx * ex2, nx * ex1 - ny * ex0
        vx, vy, vz = w.velocity[0], w.velocity[1], w.velocity[2]
        row.d, row.dz = d, dz
        row.spin = w.omega[0] * ax + w.omega[1] * ay + w.omega[2] * az
        row.ex[0], row.ex[1], row.ex[2] = ex0, ex1, ex2
        row.ey[0], row.ey[1], row.ey[2] = ey0, ey1, ey2
        row.v_n = vx * nx + vy * ny + vz * nz
        row.v_x = vx * ex0 + vy * ex1 + vz * ex2
        row.v_y = vx * ey0 + vy * ey1 + vz * ey2
        if g.soft > 0.0:
            any_soft = True
    if any_soft:
        _vertical_lookup(soil, ground, scratch)
    for i in range(n_wheels):
        row = scratch[i]
        # On soft soil the tire runs in its rut: its bottom lies the static sinkage below the
        # undisturbed surface, and only the rest of the penetration deflects the tire.
        sunk = ground[i].soft * row.static_sinkage if any_soft else 0.0
        row.d += sunk
        v_x, spin = row.v_x, row.spin
        roll_speed = spin * (radius - (row.dz - sunk) / 3.0)
        row.roll_speed = roll_speed
        # soil slip (terramechanics convention, forward travel; mirrored when reversing)
        direction = 1.0 if v_x + roll_speed >= 0.0 else -1.0
        row.soil_slip = direction * (roll_speed - v_x) / max(abs(roll_speed), abs(v_x), v_floor)
        row.slip_angle = math.atan2(row.v_y, abs(v_x) + v_floor)
        row.direction = direction
    if any_soft:
        _force_lookup(soil, ground, scratch)
    for i in range(n_wheels):
        w, g, row, o = wheels[i], ground[i], scratch[i], out[i]
        d, dz, spin = row.d, row.dz, row.spin
        ex0, ex1, ex2 = row.ex[0], row.ex[1], row.ex[2]
        ey0, ey1, ey2 = row.ey[0], row.ey[1], row.ey[2]
        v_n, v_x, v_y, roll_speed = row.v_n, row.v_x, row.v_y, row.roll_speed
        nx, ny, nz = g.normal[0], g.normal[1], g.normal[2]
        contact = dz > 0.0
        v_den = abs(roll_speed) + v_floor
        sx = (roll_speed - v_x) / v_den
        sy = -v_y / v_den
        phi = g.soft
        hard = 1.0 - phi
        fz_hard = max(kz * dz - cz * v_n, 0.0) if contact else 0.0
        k_hard = fz_hard * secant_coefficient(p.lon, p.lat, fz_hard / p_n, sx, sy, g.friction)
        target_x = hard * k_hard * sx
        target_y = hard * k_hard * sy
        fz = hard * fz_hard
        direct = 0.0  # soft-soil forces applied without tread dynamics (N, along e_x)
        moment = 0.0  # correction moment about the axle (+ about the axle vector), N m
        sinkage = 0.0
        if phi > 0.0 and contact:
            direction = row.direction
            fz_soft = max(row.load - cz * v_n, 0.0)
            fz += phi * fz_soft
            thrust, resist, lateral, torque = row.thrust, row.resistance, row.lateral, row.torque
            thrust0 = row.thrust0
            sinkage = row.static_sinkage
            # shear thrust beyond its zero-slip value goes through the tread dynamics; the
            # zero-slip thrust minus the motion resistance acts directly, faded in with speed
            target_x += phi * direction * (thrust - thrust0)
            target_y += phi * lateral
            fade = math.tanh(v_x / SOIL_FADE_SPEED)
            direct = phi * (thrust0 - resist) * fade
            # total soil moment about the axle is -T; forces at P already give -d F_x
            # the shear moment needs the wheel or the ground moving (a parked wheel is held by
            # its tread spring alone): faded in like the resistance
            moving = math.tanh((abs(v_x) + abs(roll_speed)) / SOIL_FADE_SPEED)
            moment = (
                phi
                * moving
                * (
                    d * (direction * (thrust - thrust0) + (thrust0 - resist) * fade)
                    - direction * torque
                )
            )
            sinkage = phi * sinkage
        # secant stiffnesses of the blended force-slip relation, never negative: a force that
        # pushed along its slip would feed energy in (and make the tread step unstable)
        k_x = max(target_x / sx, 0.0) if abs(sx) > 1e-9 else hard * k_hard
        k_y = max(target_y / sy, 0.0) if abs(sy) > 1e-9 else hard * k_hard
        fx = _tread_step(tread, i, 0, k_x, sx, v_den, cx, dx, dt) + direct
        fy = _tread_step(tread, i, 1, k_y, sy, v_den, cy, dy, dt)
        if not contact:
            fx = 0.0
            fy = 0.0
            moment = 0.0
        # rolling-resistance lever: the hard ground's coefficient on the hard share, the tire's
        # own flexing coefficient on the soft share (the soil forces exclude tire flexing)
        f_roll = hard * g.rolling + phi * p.rolling
        lever = f_roll * d * math.tanh(roll_speed / v_rr) if contact else 0.0
        ye = tread[i].y
        c = w.centre
        side = ye + (row.offset if contact else 0.0)
        point[i, 0] = c[0] - d * nx + lever * ex0 + side * ey0
        point[i, 1] = c[1] - d * ny + lever * ex1 + side * ey1
        point[i, 2] = c[2] - d * nz + lever * ex2 + side * ey2
        force[i, 0] = fx * ex0 + fy * ey0 + fz * nx
        force[i, 1] = fx * ex1 + fy * ey1 + fz * ny
        force[i, 2] = fx * ex2 + fy * ey2 + fz * nz
        o.fx = fx
        o.fy = fy
        o.fz = fz
        o.slip_x = sx
        o.slip_y = sy
        o.deflection = dz
        o.patch_length = 2.0 * math.sqrt(max(2.0 * radius * dz - dz * dz, 0.0))
        o.spin = spin
        o.stiffness = k_x
        # Power of the ground force on the wheel at P (velocity of the wheel's material point
        # at P: v_C + omega x (P - C)) plus that of the correction moment, and the elastic
        # energy held in the tire (on hard ground).
        rx = point[i, 0] - c[0]
        ry = point[i, 1] - c[1]
        rz = point[i, 2] - c[2]
        wx, wy, wz = w.omega[0], w.omega[1], w.omega[2]
        vx, vy, vz = w.velocity[0], w.velocity[1], w.velocity[2]
        vpx = vx + wy * rz - wz * ry
        vpy = vy + wz * rx - wx * rz
        vpz = vz + wx * ry - wy * rx
        power = force[i, 0] * vpx + force[i, 1] * vpy + force[i, 2] * vpz
        o.ground_power = power + moment * spin
        soft_deflection = row.soft_deflection if phi > 0.0 else 0.0
        o.spring_energy = 0.5 * (
            kz * (hard * row.energy_dz2 + phi * soft_deflection * soft_deflection)
            + cx * tread[i].x ** 2
            + cy * ye * ye
        )
        o.sinkage = sinkage
        o.moment = moment
        o.lever = d
        o.roll_speed = roll_speed
        couple[i] = moment


@kernel
def ground_heading(a, n):
    """The wheel's heading in the ground plane, e_x = a x n / |a x n| for the axle ``a`` and
    the ground normal ``n`` (the tire's contact frame), and |a x n|; (0, 0, 0), 0 where the
    axle stands along the normal."""
    ex0 = a[1] * n[2] - a[2] * n[1]
    ex1 = a[2] * n[0] - a[0] * n[2]
    ex2 = a[0] * n[1] - a[1] * n[0]
    norm = math.sqrt(ex0 * ex0 + ex1 * ex1 + ex2 * ex2)
    if norm > 0.0:
        return ex0 / norm, ex1 / norm, ex2 / norm, norm
    return 0.0, 0.0, 0.0, 0.0


@kernel
def _wide_contact(centre, t, width):
    """Deflection, lateral centroid offset (towards the lower edge, along the axle, >= 0) and
    width-mean squared penetration of a cylinder tread whose penetration is ``centre`` at its
    mid-plane and varies by +-``t`` across its ``width`` (module docstring)."""
    if t <= 1e-12 * width or centre >= t:
        if centre <= 0.0:
            return 0.0, 0.0, 0.0
        offset = (t * width / (6.0 * centre)) if t > 0.0 else 0.0
        return centre, offset, centre * centre + t * t / 3.0
    if centre <= -t:
        return 0.0, 0.0, 0.0
    reach = centre + t  # penetration of the lower edge
    half = 0.5 * width
    y0 = -centre / t * half  # where the penetration is zero, lower edge at +half
    return reach * reach / (4.0 * t), y0 + (half - y0) * 2.0 / 3.0, reach**3 / (6.0 * t)


@kernel
def _vertical_lookup(soil, ground, scratch):
    """Normal load, static sinkage and tire deflection of every wheel for its penetration
    (``scratch.dz``) from the vertical tables, into ``scratch``."""
    pen_axis, vertical = soil[4], soil[5]
    for i in range(scratch.shape[0]):
        row = scratch[i]
        row.load, row.static_sinkage, row.soft_deflection = vertical_at(
            pen_axis, vertical, ground[i].soil_index, row.dz
        )


@kernel
def _force_lookup(soil, ground, scratch):
    """Soil forces of every wheel at its load, soil slip and slip angle (``scratch``), and the
    zero-slip thrust, into ``scratch``; the static sinkage becomes the sinkage with slip
    sinkage."""
    load_axis, slip_axis, angle_axis, forces = soil[0], soil[1], soil[2], soil[3]
    for i in range(scratch.shape[0]):
        row, s = scratch[i], ground[i].soil_index
        thrust, resist, lateral, torque, sinkage = soil_forces_at(
            load_axis, slip_axis, angle_axis, forces, s, row.load, row.soil_slip, row.slip_angle
        )
        thrust0 = soil_forces_at(
            load_axis, slip_axis, angle_axis, forces, s, row.load, 0.0, row.slip_angle
        )[0]
        row.static_sinkage = max(row.static_sinkage, sinkage)
        row.thrust = thrust
        row.resistance = resist
        row.lateral = lateral
        row.torque = torque
        row.thrust0 = thrust0


@kernel
def _tread_step(tread, i, j, k, slip, v_den, c, d, dt):
    """Advance tread deflection ``j`` (0: x, 1: y) of wheel ``i`` exactly over ``dt``; return
    its force (N)."""
    lam = c / (d + k / v_den)
    target = k * slip / c
    t = tread[i]
    x = target + ((t.x if j == 0 else t.y) - target) * math.exp(-lam * dt)
    if j == 0:
        t.x = x
    else:
        t.y = x
    return c * x - d * lam * (x - target)
