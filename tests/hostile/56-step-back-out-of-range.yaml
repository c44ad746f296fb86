# expect: an integer in [0, 10]
kairos: 1
name: paper-learned
time: {dt: 0.01, horizon: 2.0, integrator: rk4}
graph:
  adjacency:
  - [0, 1, 0, 1]
  - [1, 0, 1, 0]
  - [0, 1, 0, 1]
  - [1, 0, 1, 0]
  pinning: [1.4, 0, 0, 1.2]
leader:
  model: forced_oscillator
  x0: [0, 0, 1.2, 1.6]
  stiffness: [0.035, 0.03]
  damping: [0.16, 0.18]
  amplitude: [0.48, 0.42]
  frequency: [0.32, 0.28]
  phase: [0.0, -1.5707963267948966]
plant:
  drift: {model: paper_planar}
  input_matrix: {model: paper_planar}
  disturbance_matrix:
    model: constant
    base: [1, 1]
control:
  u_bar: [40, 40]
  r: [0.08, 0.08]
  r_neighbour: [0.08, 0.08]
followers:
- id: 1
  offset: [-10, -6, 0, 0]
  x0: [-5, -10, 2.2, 0.8]
  disturbance:
    decay: 0.06
    channels:
    - - {kind: sin, amplitude: 0.045, frequency: 1.3, phase: 0.0}
      - {kind: cos, amplitude: 0.018, frequency: 2.2, phase: 0.0}
    - - {kind: cos, amplitude: 0.04, frequency: 1.5, phase: 0.0}
      - {kind: sin, amplitude: 0.02, frequency: 2.45, phase: 0.0}
- id: 2
  offset: [10, -6, 0, 0]
  x0: [6, -1, 0.5, 2.5]
  disturbance:
    decay: 0.06
    channels:
    - - {kind: sin, amplitude: 0.045, frequency: 1.4, phase: 0.0}
      - {kind: cos, amplitude: 0.018, frequency: 2.27, phase: 0.3}
    - - {kind: cos, amplitude: 0.04, frequency: 1.58, phase: 0.0}
      - {kind: sin, amplitude: 0.02, frequency: 2.54, phase: 0.2}
- id: 3
  offset: [-10, 6, 0, 0]
  x0: [-4, 9, 2.0, 2.3]
  disturbance:
    decay: 0.06
    channels:
    - - {kind: sin, amplitude: 0.045, frequency: 1.5, phase: 0.0}
      - {kind: cos, amplitude: 0.018, frequency: 2.34, phase: 0.6}
    - - {kind: cos, amplitude: 0.04, frequency: 1.66, phase: 0.0}
      - {kind: sin, amplitude: 0.02, frequency: 2.63, phase: 0.4}
- id: 4
  offset: [10, 6, 0, 0]
  x0: [5, 2, 0.3, 1.0]
  disturbance:
    decay: 0.06
    channels:
    - - {kind: sin, amplitude: 0.045, frequency: 1.6, phase: 0.0}
      - {kind: cos, amplitude: 0.018, frequency: 2.41, phase: 0.9}
    - - {kind: cos, amplitude: 0.04, frequency: 1.74, phase: 0.0}
      - {kind: sin, amplitude: 0.02, frequency: 2.72, phase: 0.6}
attacks:
- target: 1
  shape: decaying_sinusoids
  start: 8.0
  decay: 0.08
  channels:
  - - {kind: sin, amplitude: 0.32, frequency: 0.83, phase: 0.0}
    - {kind: cos, amplitude: 0.15, frequency: 1.64, phase: 0.45}
  - - {kind: cos, amplitude: 0.41, frequency: 0.91, phase: 0.45}
    - {kind: sin, amplitude: 0.12, frequency: 1.72, phase: 0.0}
- target: 2
  shape: decaying_sinusoids
  start: 8.0
  decay: 0.08
  channels:
  - - {kind: sin, amplitude: 0.46, frequency: 1.07, phase: 0.7}
    - {kind: cos, amplitude: 0.11, frequency: 1.41, phase: 0.75}
  - - {kind: cos, amplitude: 0.34, frequency: 1.18, phase: 0.75}
    - {kind: sin, amplitude: 0.19, frequency: 1.55, phase: 0.7}
- target: 3
  shape: decaying_sinusoids
  start: 8.0
  decay: 0.08
  channels:
  - - {kind: sin, amplitude: 0.39, frequency: 0.76, phase: 1.4}
    - {kind: cos, amplitude: 0.18, frequency: 1.89, phase: 1.05}
  - - {kind: cos, amplitude: 0.52, frequency: 0.87, phase: 1.05}
    - {kind: sin, amplitude: 0.14, frequency: 1.96, phase: 1.4}
- target: 4
  shape: decaying_sinusoids
  start: 8.0
  decay: 0.08
  channels:
  - - {kind: sin, amplitude: 0.54, frequency: 1.23, phase: 2.1}
    - {kind: cos, amplitude: 0.13, frequency: 1.52, phase: 1.35}
  - - {kind: cos, amplitude: 0.47, frequency: 1.31, phase: 1.35}
    - {kind: sin, amplitude: 0.17, frequency: 1.63, phase: 2.1}
critic:
  basis: gaussian_bowl
  normalisation: [5, 5, 3, 3]
  centres:
  - [4, 0, -6, 0]
  - [-4, 0, 6, 0]
  - [2, 3.46410161513775, -3, -5.19615242270663]
  - [-2, -3.46410161513775, 3, 5.19615242270663]
  - [-2, 3.46410161513775, 3, -5.19615242270663]
  - [2, -3.46410161513775, -3, 5.19615242270663]
  widths: 8.0
  initial_weights: 300
cost:
  q: [1, 1, 1, 1]
  kappa1: 1.0
  kappa2: 1.0
  lambda_x: auto
  attenuation: 5.0
  t_self: [1, 1, 1, 1]
  t_neighbour: [1, 1, 1, 1]
learning:
  enabled: true
  method: certified_off_policy
  compensate_neighbours: true
  hand_over: true
  learner: {basis: quadratic_bowl, evaluation: least_squares}
  certification: {period: 1.0, start: 8.0, stop: 30.0, ready_saturation: 0.9, unsaturated: 0.95, min_informativity: 0.001,
    residual_tolerance: 0.5, gain_margin: 0.95, position_feedback: 0.1, command_limit: 0.5, predicted_decrease: true, improvement: true, step_back: 11,
    recent: 2.0, policy_trust: 1.0, radius_min: 1.0}
  window: 0.25
  gamma1: 0.65
  gamma2: 1.7
  replay: {period: 0.1, start: 0.0, stop: 30.0, capacity: 80, selection: fifo, informativity_threshold: 1.0e-09}
  excitation:
    kind: sines
    amplitude: 0.075
    frequencies: [0.7, 1.9, 3.6, 5.3]
    stop: 8.0
  health: {max_weight_norm: 1.0e6, max_residual: 1.0e9, fallback: last_healthy}
deadline: {t_p: 20.0, informativity_bound: 8.0, allocation: 0.5, theta_w: 0.5, theta_j: 0.5, residual_radius: 1.0, value_bound: 1.0,
  value_rate_bound: 1000.0, operating_radius: 50.0}
