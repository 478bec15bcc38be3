# The truss floating free (no base body, momentum conserved) with APM control 2
# exactly as published (Table 2, truss; Table 3 with vd_max = 0.04 m/s), on the
# free-floating reference path: 0.5 m along the member axis, the schedule's
# breakpoints scaled by 0.5/sqrt(2). (A sqrt(2) m straight path is out of reach:
# with the mass centre fixed and the attitude kept, the docking point of this
# start reaches only 0.60 m along +y, 0.89 m along -y, within the stroke.)
# Result: the run stops at t = 34.8 s, slant_3 leaving its stroke at 5.0 m (the
# heavy sideways direction of the free structure, position GJM singular values
# 0.78 and 0.05, is not held by kp = k1 = 180). On the -y path of
# truss_ff_control2.yaml it leaves the stroke too (slant_1, 58.5 s);
# truss_ff_control2.yaml is the remedy.
# Start: leftmost vertical centred at the origin, yaw 0; slants (3.65, 4.05, 4.60) m
# as in the fixed-base case; docking point at (8.8385, -0.5192) m, attitude 90 deg.
#   space-docking simulate truss_ff_control2_paper --out out/tf2p
scenario:
  ros__parameters:
    description: "VGT truss, free-floating, control 2 with the published gains on a 0.5 m path: slant_3 leaves its stroke at 34.8 s."
    namespace: truss
    include: [vgt_truss.yaml]
    nodes: [plant_simulator, apm_control2]

/**:
  ros__parameters:
    model:
      base:
        mode: free_floating

/**/plant_simulator:
  ros__parameters:
    # base_x, base_y, base_yaw, slant_1..3  [m, m, rad, m, m, m]
    initial_positions: [0.0, 0.0, 0.0, 3.65, 4.05, 4.6]
    dt: 0.02
    substeps: 1
    duration: 120.0
    wall:
      point: [8.838508384726618, -0.019166666666666887]   # = the target [m]
      normal: [0.0, -1.0]                                  # towards the truss

/**/apm_control2:
  ros__parameters:
    target:
      pose: [8.838508384726618, -0.019166666666666887, 1.5707963267948966]
    gains:              # Table 2, truss: kp = k1, ktheta = k3 (Eq. 23)
      kp: 180.0
      ktheta: 180.0
      k1: 180.0
      k3: 180.0
    schedule:           # Table 3 except vd_max = 0.04 m/s, breakpoints x 0.5/sqrt(2)
      breakpoints: [0.125, 0.375, 0.5]   # ep1, ep2, ep_ini [m]
      v_max: 0.04                         # [m/s]
      v_min: 0.0001                       # [m/s]
      omega_max: 0.0                      # attitude held by damping (as published)
      omega_min: 0.0
