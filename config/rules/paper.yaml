# rudder_controller under the "paper" rule of launch/sim.launch.py (delfly_avoid.system.RULES)
/**/rudder_controller:
  ros__parameters:
    use_optic_flow: true
    use_appearance: true
