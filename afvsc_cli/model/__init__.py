"""The robot and its world, pure: reference trajectories, posture error, plant, firmware, odometry, disturbances, command quantisation."""
