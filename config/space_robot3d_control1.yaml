# 3-D reference docking case with APM control 1 (damping through the GJM): the same robot,
# start and port as space_robot3d_control2.yaml (see there). With no speed schedule the
# saturated potential pulls the tool centre point at its damped speed onto the port; it may
# overshoot it and cross the wall plane (precontact), which the metrics report.
#   space-docking simulate space_robot3d_control1 --out out/c1_3d
scenario:
  ros__parameters:
    description: "3-D APM control 1: the Panda on a 2,540 kg spacecraft docks on the port of space_robot3d_control2 with task damping only (no schedule); the metrics report whether it crosses the wall plane."
    namespace: space_robot3d
    include: [space_robot3d.yaml, space_robot3d_control2.yaml]
    nodes: [plant_simulator, apm_control1]

/**/apm_control1:
  ros__parameters:
    target:
      pose: [0.4268905856748122, -0.10000000000000027, 0.4068822047705315,
             -0.9762960143389195, 0.08836102261675066, 0.176722197538788, 0.0883611168168672]
    gains:
      kp: 20.0                                  # [N/m]
      ktheta: 0.5                               # [N m/rad]
      kd: [10.0, 10.0, 10.0, 0.5, 0.5, 0.5]     # 3 linear [N s/m], 3 angular [N m s/rad]
      ep_max: 0.05                              # [m]
      etheta_max: 0.1                           # [rad]
      kn_null: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
