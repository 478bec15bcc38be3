# Control 2 docks the hand (Fig. 4, docked at 95.7 s), then a PD joint hold takes over:
# one run, two controllers, switched as ros2_control switches controllers (lifecycle
# deactivate / activate). In lockstep the plant holds the state of t = 96 s until both
# transitions are confirmed, so every step is answered once, by one controller.
#   space-docking launch space_robot_control2_hold --out out/hold
scenario:
  ros__parameters:
    description: "Control 2 docks (Fig. 4), then at t = 96 s a PD joint hold takes over (a controller switch in one run)."
    namespace: space_robot
    include: [space_robot_control2.yaml]
    nodes: [plant_simulator, apm_control2, joint_hold]
    switch:
      at: [96.0]                    # [s] after docking (95.7 s)
      deactivate: [apm_control2]
      activate: [joint_hold]
    expect: "Docked at 95.7 s with no precontact; after 96 s the joints hold still (hold_error stays below a milliradian)."

/**/joint_hold:
  ros__parameters:
    hold:
      kp: [100.0]                   # [N m/rad], every arm joint
      kd: [300.0]                   # [N m s/rad]
