# The paper's ideal scenario (Section 5.1) on a Pioneer 3-DX: the eight (41), Tables 1-3
# gains, forward Euler at 5 ms, one 50 s lap. `robot.model: p3dx` fills the robot section
# from the model table (docs/robot.md): b 0.179 m (2 / DiffConvFactor / 2, params/p3dx.p),
# ARIA's caps 2.2 m/s and 500 deg/s; mass, inertia, wheel radius and torque limit assumed.
# The paper's gains track on it (docs/robot.md gives the RMS beside the PowerBot's).
name: eight-p3dx
trajectory:
  kind: eight
  x_amplitude: 1.5          # (41)
  y_amplitude: 1.5          # (41)
  period: 50.0              # s
  phase: 12.5               # s
  initial_error: [0.15, 0.2, pi/6]   # q_e(0) in the robot frame (7): m, m, rad
sampling:
  dt: 0.005                 # s
  duration: 50.0            # s, one lap
robot:
  model: p3dx               # every other key of this section from the model table
plant:
  kind: dynamic
  pd_output: acceleration   # docs/model.md, gap 5
  kp_v: 40.0                # Table 3
  kp_omega: 40.0
  kd_v: 20.0
  kd_omega: 20.0
  eta_v: 1.0
  eta_omega: 1.0
scenario: ideal
controllers:
  - name: vsc
    kind: vsc
    lambda: [1.5, 6.0, 1.0]   # Table 2
    k: [0.1, 0.1]             # Table 3
    g: [0.1, 0.3]             # Table 3
  - name: afvsc
    kind: afvsc
    lambda: [1.5, 6.0, 1.0]   # Table 2
    k: [0.1, 0.1]             # Table 3
    adaptation_rate: 1.0      # (35), docs/model.md, gap 9
    breakpoints:              # Table 1
      sigma1: [-0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3]
      sigma2: [-0.5, -0.33, -0.16, 0.0, 0.16, 0.33, 0.5]
