# The elbow's four tracking controllers on elbow_sine (Eq. 89 at 1 Hz, 3 s, 1 kHz) with
# the plant's payload mass amplitude from 0 to 1.25 x Table 9's 2.268 kg (the controllers
# keep their nominal model: the payload frozen at its constant part, 2.355 kg). At the
# last value the mass would turn negative during the run (2.355 - 2.835 < 0).
# Success: the tracking error stays below 1 deg.
#   space-docking campaign elbow_payload --out out/elbow_payload
scenario: elbow_sine
description: "the elbow's four controllers over the payload mass amplitude"
grid:
  controller: [pd_controller, pd_feedforward_controller, feedback_linearization_controller,
               sliding_mode_controller]
  plant_simulator.model.payload.mass_amplitude: {values: [0.0, 0.25, 0.5, 0.75, 1.0, 1.25],
                                                 relative: true}
metrics: [max_error_deg, rms_error_deg, final_error_deg, peak_effort]
success:
  max_error_deg: "< 1.0"
