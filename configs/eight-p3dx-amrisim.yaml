# The eight on AMRISim's Pioneer 3-DX (`AMRISim -r p3dx`), with its own ramps and caps:
# run-robot sends no SETA/SETRA and caps commands only at the robot's own 1 m/s and
# 100 deg/s. `robot.model: p3dx` fills the robot section and realistic.firmware's caps,
# ramps and SIP units from the model table (docs/robot.md); the preset's other rules and
# its timing are the ones fitted to AMRISim's PowerBot (the same simulator). `afvsc
# simulate` runs the model, `afvsc run-robot --port tcp://HOST:8101` the robot, `afvsc
# sweep --seeds N` the model's distribution over timing.
name: eight-p3dx-amrisim
trajectory:
  kind: eight
  x_amplitude: 1.5          # (41)
  y_amplitude: 1.5          # (41)
  period: 50.0              # s
  phase: 12.5               # s
  initial_error: [0.15, 0.2, pi/6]   # q_e(0) in the robot frame (7): m, m, rad
sampling:
  dt: 0.005                 # s, the plant's integration step
  duration: 50.0            # s, one lap
  control_period: 0.1       # s, the controller runs at the robot's packet (SIP) cycle
  command_delay: 1          # control periods a command travels before the robot applies it
robot:
  model: p3dx               # every other key of this section from the model table
scenario: realistic
realistic:
  quantise_commands: true   # VEL in whole mm/s, RVEL in whole deg/s, clamped to the caps
  feedback: odometry        # the controller sees only the reported odometry
  firmware:
    preset: amrisim         # AMRISim's rules and timing; caps, ramps, units: the model's
robot_settings:             # what the client sets on the robot
  max_v: 1.0                # caps on the commands sent: the robot's own 1 m/s ...
  max_omega: 1.7454         # ... and 100 deg/s
  trans_accel: null         # no SETA/SETRA: the robot keeps its own ramps
  trans_decel: null
  rot_accel: null
  rot_decel: null
controllers:
  - name: vsc
    kind: vsc
    lambda: [1.5, 6.0, 1.0]   # Table 2
    k: [0.1, 0.1]             # Table 3
    g: [0.1, 0.3]             # Table 3
  - name: afvsc             # gains from `afvsc tune` on this robot (docs/robot.md):
    kind: afvsc             # afvsc tune configs/eight-p3dx-amrisim.yaml --controller afvsc
    lambda: [1.526, 6.0, 1.0]   # --bound 'k[0]=0.02:0.5' --bound 'k[1]=0.02:0.5'
    k: [0.4731, 0.08006]        # --bound 'adaptation_rate=0.05:2' --bound 'lambda[0]=0.5:3'
    adaptation_rate: 0.05017    # --seeds 16 --maxiter 20 --popsize 8
    breakpoints:              # Table 1
      sigma1: [-0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3]
      sigma2: [-0.5, -0.33, -0.16, 0.0, 0.16, 0.33, 0.5]
  - name: afvsc-paper       # Tables 2-3 gains: lose the eight in some runs (docs/robot.md)
    kind: afvsc             # (35) as published: see docs/windup.md
    lambda: [1.5, 6.0, 1.0]   # Table 2
    k: [0.1, 0.1]             # Table 3
    adaptation_rate: 1.0      # (35), docs/model.md, gap 9
    breakpoints:              # Table 1
      sigma1: [-0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3]
      sigma2: [-0.5, -0.33, -0.16, 0.0, 0.16, 0.33, 0.5]
