# rudder_controller under cues:=appearance of launch/sim.launch.py (delfly_avoid.system.CUES)
/**/rudder_controller:
  ros__parameters:
    use_optic_flow: false
    use_appearance: true
