# the "none" rule: no rudder_controller and no mavlink_bridge run; the pilot flies straight
/**/rudder_controller:
  ros__parameters: {}
