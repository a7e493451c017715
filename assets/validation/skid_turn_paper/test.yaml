# The paper's validation test (docs/reference, Sec. 3.1, Table 1) as a measured test with targets
# only: a 10 s, 360 degree clockwise skid turn of the prototype on hard ground, every motor at
# about 80 rad/s (4 rad/s at the wheel through the 20:1 hub gear), left forward, right back.
# Table 1 gives 10 s averages per motor and per side; the text gives the total yaw and the roll.
#
# sigma (what a difference of one sigma means), per quantity:
# - motor torque, 15 N m: induction-drive torque estimates are good to 5-10% of rated torque
#   (MC_AC75 class, 271 N m: 14-27 N m); the paper's own model misses by 47.7 N m on average.
# - side-mean torque, 10 N m: the average of three motors (the estimate error averages down).
# - motor speed, 2 rad/s: the table's speeds differ by up to 10 rad/s between the motors of one
#   side (RM 70 against 80) while the commands were equal.
# - yaw, 18 deg (5%): "360 degrees in 10 s" is a round figure of the test, not a measurement
#   to the degree.
# - roll, 1 deg: 14.5 deg is read from a plot of the test.
name: skid-turn-paper-table-1
vehicle: prototype
terrain: asphalt
initial: {x: 0.0, y: 0.0, yaw_deg: 0.0, speed: 0.0}
settle: {duration_s: 1.0}
# The drive's own commands, on the motor side: the table's speeds are motor speeds, so the test
# stays true for a vehicle of another hub gear (4 rad/s at the wheel of the 20:1 prototype).
inputs: motor_speed
commands: {cmd_left_motor_speed_rad_s: 80.0, cmd_right_motor_speed_rad_s: -80.0, cmd_brake_nm: 0.0}
duration_s: 10.0
targets:
  - {channel: motor_left_mean_torque_nm, stat: mean_abs, window: [1.0, 10.0], value: 157.0, sigma: 10.0}
  - {channel: motor_right_mean_torque_nm, stat: mean_abs, window: [1.0, 10.0], value: 165.0, sigma: 10.0}
  - {channel: motor_left_mean_speed_rad_s, stat: mean, window: [1.0, 10.0], value: 79.0, sigma: 2.0}
  - {channel: motor_right_mean_speed_rad_s, stat: mean, window: [1.0, 10.0], value: -77.0, sigma: 2.0}
  - {channel: yaw_unwrapped_deg, stat: change, window: [0.0, 10.0], value: -360.0, sigma: 18.0}
  - {channel: roll_deg, stat: max_abs, window: [1.0, 10.0], value: 14.5, sigma: 1.0}
  - {channel: motor_LF_torque_nm, stat: mean_abs, window: [1.0, 10.0], value: 29.0, sigma: 15.0}
  - {channel: motor_LM_torque_nm, stat: mean_abs, window: [1.0, 10.0], value: 327.0, sigma: 15.0}
  - {channel: motor_LR_torque_nm, stat: mean_abs, window: [1.0, 10.0], value: 116.0, sigma: 15.0}
  - {channel: motor_RF_torque_nm, stat: mean_abs, window: [1.0, 10.0], value: 75.0, sigma: 15.0}
  - {channel: motor_RM_torque_nm, stat: mean_abs, window: [1.0, 10.0], value: 344.0, sigma: 15.0}
  - {channel: motor_RR_torque_nm, stat: mean_abs, window: [1.0, 10.0], value: 78.0, sigma: 15.0}
  - {channel: motor_LF_speed_rad_s, stat: mean, window: [1.0, 10.0], value: 80.0, sigma: 2.0}
  - {channel: motor_LM_speed_rad_s, stat: mean, window: [1.0, 10.0], value: 78.0, sigma: 2.0}
  - {channel: motor_LR_speed_rad_s, stat: mean, window: [1.0, 10.0], value: 80.0, sigma: 2.0}
  - {channel: motor_RF_speed_rad_s, stat: mean, window: [1.0, 10.0], value: -80.0, sigma: 2.0}
  - {channel: motor_RM_speed_rad_s, stat: mean, window: [1.0, 10.0], value: -70.0, sigma: 2.0}
  - {channel: motor_RR_speed_rad_s, stat: mean, window: [1.0, 10.0], value: -80.0, sigma: 2.0}
