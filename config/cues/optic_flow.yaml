# rudder_controller under cues:=optic_flow of launch/sim.launch.py (delfly_avoid.system.CUES)
/**/rudder_controller:
  ros__parameters:
    use_optic_flow: true
    use_appearance: false
