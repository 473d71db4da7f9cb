# The SETA/SETRA each probe sent before its schedule (SI units: m/s^2, rad/s^2); a probe not
# listed sent none (AMRISim kept its own ramps). `afvsc identify` reads this file for the
# CSVs beside it. 300 mm/s^2 = 0.3, 1000 mm/s^2 = 1.0, 100 deg/s^2 = 1.745329, 300 deg/s^2 = 5.235988.
rvel_setra100.csv: {trans_accel: 0.3, trans_decel: 0.3, rot_accel: 1.745329, rot_decel: 1.745329}
rvel_setra300.csv: {trans_accel: 1.0, trans_decel: 1.0, rot_accel: 5.235988, rot_decel: 5.235988}
vel_seta1000.csv: {trans_accel: 1.0, trans_decel: 1.0, rot_accel: 5.235988, rot_decel: 5.235988}
random3_seta1000_setra300.csv: {trans_accel: 1.0, trans_decel: 1.0, rot_accel: 5.235988, rot_decel: 5.235988}
