# The truss floating free (no base body, momentum conserved) docking with APM
# control 2 and no precontact (issue #5): the free-floating reference, 0.5 m along
# the member axis, Table 3's schedule with vd_max = 0.04 m/s and the breakpoints
# scaled by 0.5/sqrt(2). Same start as truss_ff_control2_paper.yaml (the published
# law, which leaves the slant stroke at 34.8 s): leftmost vertical centred at the
# origin, yaw 0, slants (3.65, 4.05, 4.60) m, docking point (8.8385, -0.5192) m at
# 90 deg.
# Cause. The 3 x 3 GJM (slant rates -> x, y, attitude) is square and full rank
# (singular values 0.78, 0.24, 0.015 at the start): there is no self-motion, so
# null-space damping (gains.kn_null) is exactly zero here. What goes wrong is its
# ill-conditioned direction: moving the docking point across the member axis
# (along the bays, x) is heavy and weakly actuated (task inertia 5,000-350,000 kg
# against 210 kg along the axis). The member axis is 17 deg off the structure's
# light direction at this start, so the point drifts ~5 cm sideways on the way and
# the heavy mode brings it back only in the final linear region (stiffness
# kp vd_max/ep1 = 0.32 kp): with kp = k1 = 180 its damping ratio is
# 1/2 sqrt(k1 tau1 / Lambda) = 0.17 (tau1 = ep1/vd_max = 3.125 s, Lambda ~ 5,000 kg),
# it swings, and its motion has a component normal to the wall.
# Remedy (each part needed; dW/dt = -k1 |vh|^2 - k3 w^2 <= 0 throughout):
# 1. Approach along -y (down the member axis). With the mass centre fixed and the
#    attitude kept, this start reaches 0.89 m along -y but only 0.60 m along +y;
#    the sideways correction costs up to 1 m of slant travel, and +y left the
#    stroke with every gain set tried (24 sets: kp = k1 = 450-8000, ktheta = k3 =
#    180-5000); the published law leaves it on this -y path too (slant_1, 58.5 s).
# 2. kp = k1 = 8000 N s/m (k1 = kp, Eq. 23: the equilibrium speed is still vd):
#    the heavy sideways mode of the final region critically damped (zeta = 1.1;
#    linearized at the final shape no mode oscillates). The fastest pole,
#    k1/210 kg ~ 35 1/s, times dt = 0.02 s is 0.7 < 2: the hold stays stable.
#    Measured, same start and direction: kp = k1 = 1000 -> -0.61 mm, 2000 ->
#    -0.11 mm, 4000 -> -1.1 mm with ktheta = k3 = 1000 (none with 2000 or 5000);
#    5000-12000 with ktheta = k3 = 1000-5000 (12 runs): none below -1 um.
# 3. The attitude held: Table 3's angular schedule (11.25/33.75/45 deg, 2 and
#    0.01 deg/s; the paper zeroes omega_d for the robot only, for the truss it
#    takes Table 3 except vd_max) with ktheta = k3 = 2000 (zeta =
#    1/2 sqrt(k3 tau_theta / I) = 1.3 for an attitude inertia I ~ 1,560 kg m^2,
#    tau_theta = 11.25 deg / 2 deg/s = 5.6 s). The free structure turns in
#    reaction; with ktheta = k3 = 180 it turns further and a slant leaves the
#    stroke (slant_2 at 23.8 s with kp = k1 = 8000); with omega_d = 0 and
#    k3 = 2000 it docks, but 1.6 deg off.
# Result (in process, dt = 0.02 s; dt = 0.01 s gives the same to 0.05 mm): no
# precontact, the distance never negative (+6e-6 mm at 80 s, still closing),
# contact speed 3.2e-5 m/s, docked at 41.9 s, plateau speed 0.95-1.02 vd (median
# 0.995), sideways deviation 35 mm on the way, attitude within 1.2 deg and 9e-6 deg
# at the end, slants 3.650-4.696 m (stroke 3.5-5.0), peak forces (3.3, 1.4, 2.0) N,
# momentum drift 2e-12, W never rises. The final shape (4.70, 3.68, 4.15) m is
# another member of the one-parameter family that reaches the target pose; there
# the heavy direction is parallel to the wall to 1 deg (14 deg at the end of the
# kp = k1 = 450 path).
#   space-docking simulate truss_ff_control2 --out out/tf2
scenario:
  ros__parameters:
    description: "VGT truss, free-floating, control 2 on the 0.5 m path down the member axis with kp = k1 = 8000 and the attitude held: docks with no precontact, following the schedule."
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
    duration: 80.0
    wall:
      point: [8.838508384726618, -1.019166666666667]   # = the target [m]
      normal: [0.0, 1.0]                                # towards the truss

/**/apm_control2:
  ros__parameters:
    target:
      pose: [8.838508384726618, -1.019166666666667, 1.5707963267948966]
    gains:              # kp = k1, ktheta = k3 (Eq. 23), sized for the free truss
      kp: 8000.0
      k1: 8000.0
      ktheta: 2000.0
      k3: 2000.0
    schedule:           # Table 3 except vd_max = 0.04 m/s, breakpoints x 0.5/sqrt(2)
      breakpoints: [0.125, 0.375, 0.5]   # ep1, ep2, ep_ini [m]
      v_max: 0.04                         # [m/s]
      v_min: 0.0001                       # [m/s]
      # Table 3's angular schedule: the attitude potential holds the docking face
      angular_breakpoints: [0.19634954084936207, 0.5890486225480862, 0.7853981633974483]
      omega_max: 0.03490658503988659      # 2.0 deg/s [rad/s]
      omega_min: 0.00017453292519943296   # 0.01 deg/s [rad/s]
