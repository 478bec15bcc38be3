# The free-floating truss's start-shape map: truss_ff_control2 from starts whose first
# two slants are off by up to +-0.03 m (the structure otherwise as in the scenario:
# slant_3 4.60 m, base at the origin with yaw 0). Success: docked, and the docking point
# never more than 0.1 mm beyond the wall (no precontact).
#   space-docking campaign truss_ff_start_map --out out/truss_map
scenario: truss_ff_control2
description: "truss_ff_control2's start shape: slant_1 and slant_2 within +-0.03 m"
grid:
  plant_simulator.initial_positions[3]: {linspace: [3.62, 3.68, 5]}   # slant_1 [m]
  plant_simulator.initial_positions[4]: {linspace: [4.02, 4.08, 5]}   # slant_2 [m]
metrics: [min_signed_distance, docking_time, precontact, final_distance, contact_speed,
          max_path_deviation]
success:
  docking_time: set
  min_signed_distance: "> -1e-4"
