# the old name of cues:=both (deprecated, goes in the next release): both cues
/**/rudder_controller:
  ros__parameters:
    use_optic_flow: true
    use_appearance: true
