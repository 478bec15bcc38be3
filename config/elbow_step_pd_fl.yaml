# The elbow joint step (elbow_step.yaml) with a controller switch in the run: PD until
# t = 1.5 s, then feedback linearization (lifecycle deactivate / activate, the plant holding
# the step in lockstep until both are confirmed).
#   space-docking launch elbow_step_pd_fl --out out/pd_fl
scenario:
  ros__parameters:
    description: "Elbow joint step, PD until t = 1.5 s, then feedback linearization (a controller switch in one run)."
    namespace: elbow
    include: [elbow_step.yaml]
    nodes: [plant_simulator, ik_trajectory, pd_controller, feedback_linearization_controller]
    switch:
      at: [1.5]                    # [s]
      deactivate: [pd_controller]
      activate: [feedback_linearization_controller]
    expect: "PD leaves a steady error under gravity and the payload; FL takes it to the trajectory after 1.5 s."

/**/feedback_linearization_controller:
  ros__parameters:
    internals_every: 10              # ~/internals at 100 Hz, as pd_controller (elbow_step.yaml)
