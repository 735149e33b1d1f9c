# cues:=none: no rudder_controller and no mavlink_bridge run; the pilot flies straight
/**/rudder_controller:
  ros__parameters: {}
/**/delfly_sim:
  ros__parameters:
    # lock-step without a controller: each frame waits for its optic-flow cues instead
    lockstep_answer: "optic_flow"
