# The paper's controller (de Croon et al., sec. 4, fig. 6) with its literal detection
# thresholds: tau_OF < 2 s and sigma_OF < 2 s, or TMG < 2.2 bits. They hold for the
# paper's texton dictionary and its DelFly camera only; a threshold for another dictionary
# or camera comes from `evaluate_cues --calibrate` (docs/evaluation.md). The paper's
# controller with the calibrated thresholds is one parameter away: controller: paper.
# Use: rudder_controller --ros-args --params-file config/paper.yaml  (any namespace)
/**/rudder_controller:
  ros__parameters:
    controller: "paper"
    tau_max: 2.0
    tau_sigma_max: 2.0
    entropy_threshold: 2.2
