# The prototype (prototype.yaml) with the numbers the paper does not publish fitted to its skid
# turn (issue 14): `skidsteer validate --vehicle <previous version of this file> --fit --seed 0`
# (skidsteer_env/validation/skid_calibration.py; the record of the fit, with every set within a
# chi2 of 4 of the best, is assets/validation/skid_calibration.json). Fitted to the calibration
# targets only: Table 1's side-mean motor torques and speeds, the 360 deg in 10 s and the
# 14.5 deg roll, with the spin kept in place (drift < 0.25 m) and every wheel loaded (> 1 kN).
# The six per-motor torques are predictions. Nine numbers, each with its bounds in
# skid_calibration.PARAMETERS; the values below are the fit's, rounded to 4-5 digits.
# Skid turn: yaw -357 deg (target -360), roll 14.4 deg (14.5), side means 162/163 N m
# (157/165), drift 0.18 m, lowest wheel load 4.2 kN (LF). A second seed finds the same
# calibration (yaw -362, roll 14.7, 159/162 N m) with different numbers.
# Predicted per-motor torque error 58.8 N m (second seed 51.4; the paper's own model 47.7): the
# targets leave the split between the motors of a side open. Over the 228 sets of the fit within
# a chi2 of 4 of the best, the prediction spans 38-82 N m (median 59).
# NOT the default vehicle, because one vehicle cannot be both (docs/PHYSICS.md 9.1): the spin at
# 80 rad/s needs a slow tread, R x 80 / G of 1.1-1.4 m/s in a Coulomb estimate and 1.79 m/s in
# this model (G / R = 44.7 per m), and the 25 m/s design needs G / R <= 42 per m at the
# MC_AC75's 1047 rad/s (top speed here 23.4 m/s).
# The paper measured "a similarly designed prototype" (Sec. 3.1), not its 25 m/s design.
# Its struts are far softer than a road vehicle's (ride 0.34 Hz middle, 0.43 Hz ends, against
# ~1-1.5 Hz; static strut sag up to 1.3 m): a 14.5 deg roll needs them. With the arm angles and
# length fitted too (12 numbers) the fit is no better (chi2 2.85) and the arms stay near
# horizontal; with a ride floor of 0.8 Hz the roll is not reached (0.63 Hz, 13.6 deg at best).
#
# prototype.yaml's own description, for the numbers not changed here:
# The reference prototype: a ~9 t six-wheeled, skid-steered series hybrid (paper, Sec. 2).
# The paper publishes no dimensions or masses. This set is chosen to be self-consistent with
# what its Table 1 implies (PHYSICS.md section 1): ~9 t, ~2 m track, ~3 m between front and
# rear axles, 0.5 m wheel radius, hub gear ratio ~20 (80 rad/s motor speed in the skid turn is
# 4 rad/s at the wheel; 25 m/s top speed is 50 rad/s wheel, 1000 rad/s motor, under the 10,000 rpm
# of an MC_AC75-class motor). Side torque in the skid turn (~470 N m motor, 9.4 kN m wheel) gives
# ~19 kN per side, 0.43 of the weight: the sliding friction of the truck curves below. Consistent.
# Every number that is not derived from these is marked "assumption".
# Vehicle frame: x forward, y left, z up; origin mid-wheelbase on the centre line at the height
# of the wheel centres in the design position. SI units; angles in degrees.
name: prototype-skid-calibrated

chassis:
  mass: 7440.0          # 9000 kg total (Table 1 class) minus 6 x (200 wheel + 60 roadarm)
  # Solid box of the sprung mass, 4.6 x 1.5 x 1.0 m (m/12 (b^2+c^2)), rounded; assumption.
  inertia: [2000.0, 13700.0, 14500.0]
  cg: [0.0, 0.0, 0.35]  # 0.835 m above ground at ride height; assumption (Crusher-like body)
  length: 4.6           # body 4.6 m long (Crusher: 5.1 m); assumption
  width: 1.5            # fits between the tires (track 2.0 m - tire width 0.35 m - clearance)
  height: 1.0           # assumption
  box_centre: [0.0, 0.0, 0.425]  # underside 0.41 m above ground (Crusher ground clearance)
  ground_friction: 0.5  # body sliding on ground when high-centred; assumption

# Leading (front), trailing (middle), trailing (rear) on both sides (paper Fig. 3).
# Pivots placed so that wheel centres sit at x = +1.5, 0, -1.5 m and y = +-1.0 m (track 2.0 m)
# with 0.7 m arms horizontal in the design position. Struts vertical, 0.6 m long at design,
# attached 0.42 m along the arm (motion ratio 0.6).
# Arm length and angle set how strongly tire forces jack the body through the hub-motor arms
# (vertical effect ~ pivot height above ground / horizontal arm length = 0.71 here). With
# 0.5 m arms 20 deg down (factor 1.43) the diagonal load shift under differential torque lifted
# whole wheels off the ground and the navigator could not hold a 20 m curve at 10 m/s; at 0.7 m
# the skid turn also comes closer to Table 1 (torque error 75 vs 103 N m). Assumption, chosen.
roadarms:
  # Fitted wheelbase 3.888 m and track 1.885 m (was 3.0 and 2.0): arms as before (0.7 m,
  # horizontal, vertical struts 0.42 m along them), moved with the wheel centres.
  LF: {pivot: [1.2442, 0.94250, 0.0], orientation: leading, length: 0.7, design_angle: 0.0,
       strut_chassis_point: [1.6642, 0.94250, 0.6], strut_arm_point: 0.42}
  LM: {pivot: [0.70, 0.94250, 0.0], orientation: trailing, length: 0.7, design_angle: 0.0,
       strut_chassis_point: [0.28, 0.94250, 0.6], strut_arm_point: 0.42}
  LR: {pivot: [-1.2442, 0.94250, 0.0], orientation: trailing, length: 0.7, design_angle: 0.0,
       strut_chassis_point: [-1.6642, 0.94250, 0.6], strut_arm_point: 0.42}
  RF: {pivot: [1.2442, -0.94250, 0.0], orientation: leading, length: 0.7, design_angle: 0.0,
       strut_chassis_point: [1.6642, -0.94250, 0.6], strut_arm_point: 0.42}
  RM: {pivot: [0.70, -0.94250, 0.0], orientation: trailing, length: 0.7, design_angle: 0.0,
       strut_chassis_point: [0.28, -0.94250, 0.6], strut_arm_point: 0.42}
  RR: {pivot: [-1.2442, -0.94250, 0.0], orientation: trailing, length: 0.7, design_angle: 0.0,
       strut_chassis_point: [-1.6642, -0.94250, 0.6], strut_arm_point: 0.42}

roadarm:
  mass: 60.0            # forged steel arm with hub carrier; assumption
  inertia: 2.5          # ~ m L^2 / 12 for a 0.7 m arm; assumption

# Fitted (was one rate 164.5 kN/m for a 1.1 Hz ride, free length 0.7232 m, an even split):
# rates per axle and a static split end : middle : end = 0.687 : 1.627 : 0.687 of the mean
# strut force (the middle wheels carry 54% of the weight). Strut design length 0.6 m; free
# length = 0.6 m + share x 20.3 kN / rate (the mean static strut force of the prototype).
strut:
  rate: 25077.0         # middle struts (the axles below change the ends)
  damping: 14300.0      # unchanged (wheel 5.1 kN s/m)
  free_length: 1.9171   # 0.6 + 1.627 x 20.3 kN / 25.08 kN/m
  rebound_damping_factor: 1.0
  axles:
    front: {rate: 17369.0, free_length: 1.4023}  # 0.6 + 0.687 x 20.3 kN / 17.37 kN/m
    rear: {rate: 17369.0, free_length: 1.4023}   # as front

bump_stop:
  jounce: 0.3467        # fitted (was 0.15: the stops capped the roll near 8.5 deg)
  rebound: 0.3467       # fitted, as jounce
  stiffness: 500000.0   # rubber stop rate at the wheel; assumption
  progressive: 1.0      # cubic hardening on: F = k d (1 + (d / 0.02)^2)
  progressive_length: 0.02
  damping: 5000.0

wheel:
  mass: 200.0           # tire + rim + hub motor stator + gear; assumption
  spin_inertia: 12.0    # rotating tire and rim about the axle (~0.4 m R^2 of 120 kg); assumption
  tilt_inertia: 8.0     # about a diameter; assumption

tire:
  model: force-slip
  radius: 0.5830        # fitted (prototype 0.5)
  width: 0.35           # assumption (truck tire)
  radial_stiffness: 1.0e6   # N/m, truck tire order of magnitude; assumption
  radial_damping: 2500.0    # N s/m; assumption
  longitudinal_stiffness: 6.0e5  # tread/carcass stiffness of the first-order tire (Rill); assumption
  longitudinal_damping: 2000.0
  lateral_stiffness: 4.0e5
  lateral_damping: 1500.0
  rolling_resistance: 0.015  # truck tire on asphalt (Chrono truck TMeasy files; PHYSICS.md 3)
  slip_speed_floor: 0.002    # v_N, m/s (Rill TMeasy); small: the tread spring holds a parked vehicle
  inflation_pressure: 120000.0  # Pa; off-road setting of a central tire inflation system; assumption
  carcass_pressure: 30000.0     # Pa; assumption
  force_slip:
    nominal_load: 15000.0   # p_n: about the static wheel load of this vehicle
    # The truck-dry-asphalt curves (Chrono truck slopes and slips, one sliding value both ways)
    # at a fitted friction level of 0.8616 x theirs: sliding 0.646 at p_n, as the 0.65 given
    # for dry asphalt by Noon (Engineering Analysis of Vehicular Accidents, CRC 1994).
    preset: truck-dry-asphalt
    longitudinal:
      nominal: {peak: 0.77543, sliding: 0.64619}
      double: {peak: 0.67032, sliding: 0.55831}
    lateral:
      nominal: {peak: 0.65395, sliding: 0.64619}
      double: {peak: 0.62552, sliding: 0.55831}

drive:
  # Fitted (was 20): with the radius, G / R = 44.7 per m, a tread speed of 1.79 m/s at 80 rad/s.
  gear_ratio: 26.047
  max_wheel_torque: 12706.0 # 271 N m x 1.8 overtorque x 26.047 (MC_AC75 class, PHYSICS.md 6)
  max_brake_torque: 12000.0  # per wheel; locks a wheel at 0.9 x 2 p_n x R with margin; assumption
  speed_controller: {kp: 3000.0, ki: 15000.0}  # per side, at the wheel; tuned here

aero:
  cd_a: 4.0                # Cd 0.9 x ~4.5 m^2 frontal area; assumption
  air_density: 1.225       # PHYSICS.md section 2
  centre_of_pressure: [0.0, 0.0, 0.45]

# Series hybrid power system (six hub induction motors, Li-ion pack, diesel genset):
# assets/power/default.yaml, every component a section that can be resized or swapped, e.g.
# --set power.battery.cells_parallel=4. Its gear ratio and brake capacity are drive's above.
power: default
