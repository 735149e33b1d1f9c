# rudder_controller under the "appearance" rule of launch/sim.launch.py (delfly_avoid.system.RULES)
/**/rudder_controller:
  ros__parameters:
    use_optic_flow: false
    use_appearance: true
