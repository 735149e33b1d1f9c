# The paper's controller (de Croon et al., sec. 4, fig. 6) with its literal values:
# tau_OF < 2 s and sigma_OF < 2 s, or TMG < 2.2 bits; the yaw gate at 12 deg/s; the turn
# c = -0.8 for 1.5 s (delfly_avoid.control.paper.LITERAL). The thresholds hold for the
# paper's texton dictionary and its DelFly camera only; a threshold for another dictionary
# or camera comes from `evaluate_cues --calibrate` (docs/evaluation.md). The paper's
# controller with the calibrated thresholds is one parameter away: controller: paper.
# Use: rudder_controller --ros-args --params-file config/paper_literal.yaml  (any namespace)
/**/rudder_controller:
  ros__parameters:
    controller: "paper"
    paper:
      tau_max: 2.0
      tau_sigma_max: 2.0
      entropy_threshold: 2.2
      yaw_rate_gate_deg_s: 12.0
      turn_sequence: [-0.8, 1.5]
