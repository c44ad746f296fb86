# Kairos scenario, schema 1. Field reference with defaults: docs/scenario.md.
# Section VI with certified off-policy learning: the admissible fixed-weight critic of
# paper-baseline.yaml is the first certified critic; a learner fits the value of the
# certified policy from exploration-compensated residuals, and replaces it only through
# a certified hand-over (docs/learning.md).
kairos: 1
name: paper-learned

time:
  dt: 0.01          # Ts, RK4 (Section VI)
  horizon: 60.0
  integrator: rk4

graph:
  # Cycle C4: a12 = a21 = a23 = a32 = a34 = a43 = a41 = a14 = 1.
  adjacency:
    - [0, 1, 0, 1]
    - [1, 0, 1, 0]
    - [0, 1, 0, 1]
    - [1, 0, 1, 0]
  pinning: [1.4, 0, 0, 1.2]   # B0 = diag(1.4, 0, 0, 1.2)

leader:
  # v0x' = -0.035 p0x - 0.160 v0x + 0.480 cos(0.32 t)
  # v0y' = -0.030 p0y - 0.180 v0y + 0.420 sin(0.28 t)   (sin = cos with phase -pi/2)
  model: forced_oscillator
  x0: [0, 0, 1.2, 1.6]
  stiffness: [0.035, 0.030]
  damping: [0.160, 0.180]
  amplitude: [0.480, 0.420]
  frequency: [0.32, 0.28]
  phase: [0.0, -1.5707963267948966]

plant:
  drift:
    model: paper_planar   # Section VI's F_ix, F_iy, c_i, theta_i = 0.7 (i-1); values are the defaults
  input_matrix:
    model: paper_planar   # g_ix = 1 + 0.08 cos(0.30 p_ix + 0.20 (i-1)), g_iy = 0.95 + 0.08 sin(0.25 p_iy - 0.20 (i-1))
  disturbance_matrix:
    model: constant       # d_i = col(0, I_2)
    base: [1, 1]

control:
  u_bar: [40, 40]   # U_bar = 40 I
  r: [0.08, 0.08]   # R_i = 0.08 I
  r_neighbour: [0.08, 0.08]   # R_ij (not in the paper): same as R_i

followers:
  - id: 1
    offset: [-10, -6, 0, 0]
    x0: [-5, -10, 2.2, 0.8]
    disturbance:   # omega_1(t) = exp(-0.06 t) (...), Section VI
      decay: 0.06
      channels:
        - [{kind: sin, amplitude: 0.045, frequency: 1.3, phase: 0.0},
           {kind: cos, amplitude: 0.018, frequency: 2.2, phase: 0.0}]
        - [{kind: cos, amplitude: 0.04, frequency: 1.5, phase: 0.0},
           {kind: sin, amplitude: 0.02, frequency: 2.45, phase: 0.0}]
  - id: 2
    offset: [10, -6, 0, 0]
    x0: [6, -1, 0.5, 2.5]
    disturbance:   # omega_2(t) = exp(-0.06 t) (...), Section VI
      decay: 0.06
      channels:
        - [{kind: sin, amplitude: 0.045, frequency: 1.4, phase: 0.0},
           {kind: cos, amplitude: 0.018, frequency: 2.27, phase: 0.3}]
        - [{kind: cos, amplitude: 0.04, frequency: 1.58, phase: 0.0},
           {kind: sin, amplitude: 0.02, frequency: 2.54, phase: 0.2}]
  - id: 3
    offset: [-10, 6, 0, 0]
    x0: [-4, 9, 2.0, 2.3]
    disturbance:   # omega_3(t) = exp(-0.06 t) (...), Section VI
      decay: 0.06
      channels:
        - [{kind: sin, amplitude: 0.045, frequency: 1.5, phase: 0.0},
           {kind: cos, amplitude: 0.018, frequency: 2.34, phase: 0.6}]
        - [{kind: cos, amplitude: 0.04, frequency: 1.66, phase: 0.0},
           {kind: sin, amplitude: 0.02, frequency: 2.63, phase: 0.4}]
  - id: 4
    offset: [10, 6, 0, 0]
    x0: [5, 2, 0.3, 1.0]
    disturbance:   # omega_4(t) = exp(-0.06 t) (...), Section VI
      decay: 0.06
      channels:
        - [{kind: sin, amplitude: 0.045, frequency: 1.6, phase: 0.0},
           {kind: cos, amplitude: 0.018, frequency: 2.41, phase: 0.9}]
        - [{kind: cos, amplitude: 0.04, frequency: 1.74, phase: 0.0},
           {kind: sin, amplitude: 0.02, frequency: 2.72, phase: 0.6}]

# Actuator-side FDI u_ai(t), active from t_a = 8 s (Section VI).
attacks:
  - target: 1      # theta_1 = 0.0, varphi_1 = 0.45
    shape: decaying_sinusoids
    start: 8.0
    decay: 0.08
    channels:
      - [{kind: sin, amplitude: 0.32, frequency: 0.83, phase: 0.0},
         {kind: cos, amplitude: 0.15, frequency: 1.64, phase: 0.45}]
      - [{kind: cos, amplitude: 0.41, frequency: 0.91, phase: 0.45},
         {kind: sin, amplitude: 0.12, frequency: 1.72, phase: 0.0}]
  - target: 2      # theta_2 = 0.7, varphi_2 = 0.75
    shape: decaying_sinusoids
    start: 8.0
    decay: 0.08
    channels:
      - [{kind: sin, amplitude: 0.46, frequency: 1.07, phase: 0.7},
         {kind: cos, amplitude: 0.11, frequency: 1.41, phase: 0.75}]
      - [{kind: cos, amplitude: 0.34, frequency: 1.18, phase: 0.75},
         {kind: sin, amplitude: 0.19, frequency: 1.55, phase: 0.7}]
  - target: 3      # theta_3 = 1.4, varphi_3 = 1.05
    shape: decaying_sinusoids
    start: 8.0
    decay: 0.08
    channels:
      - [{kind: sin, amplitude: 0.39, frequency: 0.76, phase: 1.4},
         {kind: cos, amplitude: 0.18, frequency: 1.89, phase: 1.05}]
      - [{kind: cos, amplitude: 0.52, frequency: 0.87, phase: 1.05},
         {kind: sin, amplitude: 0.14, frequency: 1.96, phase: 1.4}]
  - target: 4      # theta_4 = 2.1, varphi_4 = 1.35
    shape: decaying_sinusoids
    start: 8.0
    decay: 0.08
    channels:
      - [{kind: sin, amplitude: 0.54, frequency: 1.23, phase: 2.1},
         {kind: cos, amplitude: 0.13, frequency: 1.52, phase: 1.35}]
      - [{kind: cos, amplitude: 0.47, frequency: 1.31, phase: 1.35},
         {kind: sin, amplitude: 0.17, frequency: 1.63, phase: 2.1}]

critic:
  # The admissible fixed-weight critic: a bowl phi_k = 1 - exp(-||chi_bar - c_k||^2 / sigma^2)
  # with centres c = (4 cos th, 4 sin th, -6 cos th, -6 sin th), th in {0, 60, 120} deg,
  # and their negatives, width 8. Near chi = 0 the Hessian is positive definite
  # (|c| < sigma) with a positive position-velocity block, so the velocity
  # gradient that drives the policy carries position feedback and damping;
  # W = 300 keeps the sampled velocity loop (Ts = 0.01) well below chattering.
  # docs/control-design.md derives the layout and shows the measured sweep.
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
  q: [1, 1, 1, 1]        # Q_i (not in the paper)
  kappa1: 1.0            # kappa_i1
  kappa2: 1.0            # kappa_i2
  lambda_x: auto         # synthesised from T_p (kairos-design prints it)
  attenuation: 5.0       # gamma_i
  t_self: [1, 1, 1, 1]   # T_ii over varpi_i = col(omega_i, u_ai)
  t_neighbour: [1, 1, 1, 1]

learning:
  enabled: true
  method: certified_off_policy
  compensate_neighbours: true
  hand_over: true           # false: the control run (learns and certifies, never hands over)
  learner:
    basis: quadratic_bowl   # V = a|p_bar|^2 + b p_bar.v_bar + c|v_bar|^2, a bowl by construction
    evaluation: least_squares   # policy evaluation on the stored windows, then the greedy step
  certification:
    period: 1.0             # an attempt every second ...
    start: 8.0              # ... from 8 s (after the exploration) ...
    stop: 30.0              # ... to 30 s
    ready_saturation: 0.9   # only when max |u|/u_bar < 0.9 over the last `recent` s
    unsaturated: 0.95       # evaluate on windows with every |u|/u_bar < 0.95
    min_informativity: 1.0e-3   # inverse condition number of those windows
    residual_tolerance: 0.5
    gain_margin: 0.95       # sampled-data gain limit: Ts |d(G mu)/d chi_v| <= 0.95
    position_feedback: 0.1  # b >= 0.1 * 2 sqrt(a c)
    damping: 0.5            # damping ratio of the linearised closed loop >= 0.5 (at the recent loop's least G)
    command_limit: 0.9      # the candidate's command on the last 2 s within 0.9 u_bar (the readiness bound)
    predicted_decrease: true   # its value falls along the recent windows under its own policy
    improvement: true       # its own value, evaluated on the same windows, is not above the value in charge
    step_back: 2            # a refused greedy step is tried again at 1/2 and 1/4 of the way from the learned critic in charge
    recent: 2.0
    policy_trust: 1.0       # no trust region (1 = off with least squares)
    radius_min: 1.0
  window: 0.25            # T_i
  gamma1: 0.65
  gamma2: 1.70
  replay:
    period: 0.1           # a window ends every 0.1 s ...
    start: 0.0
    stop: 30.0            # ... until 30 s
    capacity: 80          # the last 80 windows (8 s)
    selection: fifo
    informativity_threshold: 1.0e-9
  excitation:             # exploration inside the tanh, |u| < u_bar still holds
    kind: sines
    amplitude: 0.075
    frequencies: [0.7, 1.9, 3.6, 5.3]
    stop: 8.0
  health:
    max_weight_norm: 1.0e6
    max_residual: 1.0e9
    fallback: last_healthy

deadline:
  t_p: 20.0               # the assigned deadline T_p
  informativity_bound: 8.0    # bar T_E = the end of the exploration
  allocation: 0.5         # vartheta_T
  theta_w: 0.5
  theta_j: 0.5
  residual_radius: 1.0    # deadline met when ||chi(t)|| <= 1 from the entry time on
  value_bound: 1.0        # bar c_i
  value_rate_bound: 1000.0  # L_dV
  operating_radius: 50.0  # r_Omega

