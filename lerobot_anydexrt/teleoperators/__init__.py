"""LeRobot teleoperators shipped by the plugin (one folder per device, LeRobot's convention)."""
