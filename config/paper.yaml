# The paper's literal detection thresholds (de Croon et al., sec. 4): tau_OF < 2 s and
# sigma_OF < 2 s, or TMG < 2.2 bits. They hold for the paper's texton dictionary and its
# DelFly camera only; a threshold for another dictionary or camera comes from
# `evaluate_cues --calibrate` (see the README, "Calibrating the thresholds").
# Use: rudder_controller --ros-args --params-file config/paper.yaml  (any namespace)
/**/rudder_controller:
  ros__parameters:
    tau_max: 2.0
    tau_sigma_max: 2.0
    entropy_threshold: 2.2
