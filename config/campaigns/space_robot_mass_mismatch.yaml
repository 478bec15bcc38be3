# The space robot's control 2 (space_robot_control2, Fig. 4) with the controller's model
# masses and inertias each off by up to +-20 % (uniform draws, independent per body; the
# plant keeps the true values). Success: docked with the docking point never more than
# 0.1 mm beyond the wall.
#   space-docking campaign space_robot_mass_mismatch --out out/mass_mismatch
scenario: space_robot_control2
description: "control 2 with the controller's masses and inertias off by up to +-20 %"
monte_carlo:
  seed: 2026
  draws: 32
  parameters:
    apm_control2.model.masses[0]: {uniform: [0.8, 1.2], relative: true}     # base
    apm_control2.model.masses[1]: {uniform: [0.8, 1.2], relative: true}     # arm 1
    apm_control2.model.masses[2]: {uniform: [0.8, 1.2], relative: true}     # arm 2
    apm_control2.model.masses[3]: {uniform: [0.8, 1.2], relative: true}     # hand
    apm_control2.model.inertias[0]: {uniform: [0.8, 1.2], relative: true}
    apm_control2.model.inertias[1]: {uniform: [0.8, 1.2], relative: true}
    apm_control2.model.inertias[2]: {uniform: [0.8, 1.2], relative: true}
    apm_control2.model.inertias[3]: {uniform: [0.8, 1.2], relative: true}
metrics: [min_signed_distance, precontact, docking_time, final_distance, contact_speed,
          max_path_deviation, schedule_error]
success:
  docking_time: set
  min_signed_distance: "> -1e-4"
