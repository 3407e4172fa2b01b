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
  B1: 2.688870637976247
  B2: 0.6598895436846995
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
  contour: null
  k_wall: 119990.68099716019
  k_b_wall: 241.63401901228013
  friction_coefficient: 0.0
  friction_velocity_scale: 0.001
  law: {}
friction:
  Fc1: 2.30836293154983
  Fc2: 0.17012156310260595
  velocity_scale: 0.001340024805453223
controller: !JointExcitationParameters
  period: 0.002
  kp: [1500.0, 60.0]
  kd: [80.0, 3.0]
  free_tip: [0.25, 0.3]
  amplitudes: [0.2, 0.4]
  frequencies: [0.3, 0.7, 1.3, 2.1]
  move_time: 1.0
  free_time: 6.0
  press_force: 40.0
  press_amplitude: 35.0
  press_frequencies: [3.1, 7.3, 11.7]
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
feedforward: !NoFeedforward {}
approach: {}
start:
  tip: [0.47, 0.35]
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
duration: 18.0
simulator:
  integration_scheme: runge_kutta3
  max_step_size: 0.1
  accuracy: 3.0e-07
  use_error_control: true
  start_time: 0.0
  target_realtime_rate: 0.0
  publish_every_time_step: false
plugins: [contour_tracking.systems.excitation]
