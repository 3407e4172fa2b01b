arm:
  m1: 17.9
  m2: 3.25
  I1: 0.54
  I2: 0.04
  J1: 0.167
  J2: 0.019
  l1: 0.4
  l2: 0.28
  lc1: 0.277
  lc2: 0.09
  B1: 3.0
  B2: 0.6
  tau1_max: 200.0
  tau2_max: 40.0
plant:
  time_step: 0.0
wall:
  line:
    a: 0.0
    b: -2.0
    c: 0.5
    d: 0.5
    solid_side: 1
  contour:
    centre: [0.6, 0.3]
    radius: 0.1
    solid: disc
    start_angle: 3.141592653589793
  k_wall: 100000.0
  k_b_wall: 200.0
  friction_coefficient: 0.0
  friction_velocity_scale: 0.001
  law: {}
friction:
  Fc1: 2.0
  Fc2: 0.2
  velocity_scale: 0.001
controller:
  k_Pf: 2.0
  k_If: 0.0
  k_Df: 0.1
  k_Pv: 1000.0
  k_Iv: 100.0
  k_Dv: 3.0
  period: 0.002
  derivative:
    cutoff: 3.0
  frame: {}
references:
  normal_force: 10.0
  cruise_speed: 0.01
  accel_time: 1.0
  decel_time: 1.0
  distance: 0.05
  start_time: 0.0
  passes: 1
  dwell: 0.5
  force_profile: null
feedforward:
  k_V: 1.5
  k_F: 1.5
approach: {}
start:
  tip: [0.47, 0.3]
  elbow_sign: -1
sensor:
  noise_std: 0.0
  seed: 0
  bias: [0.0, 0.0]
  time_constant: 0.0
loop:
  delay_samples: 0
  actuator_bandwidth: 0.0
  encoder_counts: 0
  velocity_cutoff: 0.0
  force_sensor_period: 0.0
duration: 10.0
simulator:
  integration_scheme: runge_kutta3
  max_step_size: 0.1
  accuracy: 3.0e-07
  use_error_control: true
  start_time: 0.0
  target_realtime_rate: 0.0
  publish_every_time_step: false
plugins: []
