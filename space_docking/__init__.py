"""space_docking: APM soft docking of free-floating structures, manipulator tracking control.

Layers, lowest first; a module imports only from its own group or a lower rank, never
a sibling of the same rank (checked by ``test/test_layers.py``, which holds the list):

0. core: this package, ``errors``, ``params``, ``cpu_awake``, ``jsonfile``, ``names``,
   ``domains``, ``se3`` (the 3-D pose and free-flyer conventions)
1. ``bag`` (rosbag2 files) | ``control`` (the laws)
2. ``scenario`` (scenario and params YAML files)
3. ``models`` (plants, pure numpy)
4. ``planning`` (trajectories, IK, the JointTable and its message conversion)
5. ``sim`` (the loop without ROS, plant and controller configurations)
6. ``tracking_run`` (the elbow runs' reference and tracking metrics) | ``preflight`` (checks
   before a docking run)
7. ``analysis`` (metrics, bags read back, reports, the sweep) | ``nodes`` (thin rclpy nodes)
   | ``catalog`` (the nodes and their specs) | ``rostools`` (topic and param verbs)
8. ``run`` (a scenario in process or as node processes)
9. ``demo`` | ``loopprofile`` | ``paramdoc`` | ``campaign`` (many runs of a scenario on Dask)
10. ``bench`` | ``cli`` (the ``space-docking`` command)

core, control, scenario, models, planning, sim, tracking_run and preflight never import rclpy or a ROS
message package (neither at the top nor inside a function).
"""

__version__ = "0.1.0"
