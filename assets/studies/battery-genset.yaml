# Battery size against genset size on the whole perryman-1-outer course (3.5 km of hills, the
# course on which the prototype's pack runs down: README, "The navigator on the whole courses").
#   skidsteer sweep assets/studies/battery-genset.yaml --out runs/battery-genset
# 4 x 3 = 12 whole-course runs, ~20-60 s each on one core.
name: battery-genset
description: >
  Battery strings in parallel (each string 192 cells in series, 73 kg of cells) against genset
  size on the whole perryman-1-outer course at its own speed profile: fuel, course time, SOC at
  the end. The pack's mass follows its cell count (follow: battery_mass); the genset's mass does
  not (no data on it here).
vehicle: prototype
follow: [battery_mass]
run:
  course: perryman-1-outer
factors:
  power.battery.cells_parallel:
    values: [2, 3, 4, 6]
    label: battery strings in parallel
    unit: strings of 192 cells
  # Genset size as a torque scale of engine and generator, the way ADVISOR sizes a component
  # (fc_trq_scale, gc_trq_scale: torque curves and the torque axes of the BSFC and efficiency
  # maps scale together, so power at each speed scales and the map's shape is kept; the
  # generator data in assets/power/default.yaml is itself GC_PM63 scaled x1.2 this way).
  # 1.0 = the prototype's 57 kW (electrical peak); the table's genset_peak_kw gives each size.
  genset_power:
    scale:
      - power.engine.max_torque_nm
      - power.engine.bsfc_torque_nm
      - power.engine.friction.torque_nm
      - power.generator.max_torque.torque_nm
      - power.generator.efficiency.torque_nm
    values: [0.75, 1.0, 1.5]
    label: genset size
    unit: x 57 kW
metrics:
  - completed
  - time_s
  - fuel_l
  - soc_end
  - source_energy_kwh
  - energy_per_km_kwh
  - mobility
  - mean_slip
  - vehicle_mass_kg
  - genset_peak_kw
pareto: {x: fuel_l, y: time_s}
