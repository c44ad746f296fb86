# Kairos scenario, schema 1 (docs/scenario.md).
# Five planar followers on a directed ring with a chord, two pinned, damped
# double-integrator drift, constant input gains, FDI on followers 2 and 5,
# the fixed bowl critic of paper-baseline.yaml. A second topology for the
# distributed-equals-in-process tests (the graph is not symmetric).
kairos: 1
name: directed-ring5

time:
  dt: 0.01
  horizon: 20.0

graph:
  # 2 <- 1, 3 <- 2, 4 <- 3, 5 <- 4, 1 <- 5 (a directed cycle) and 3 <- 1 (a chord).
  adjacency:
    - [0,   0, 0, 0, 1]
    - [1,   0, 0, 0, 0]
    - [0.5, 1, 0, 0, 0]
    - [0,   0, 1, 0, 0]
    - [0,   0, 0, 1, 0]
  pinning: [1.5, 0, 0, 0.8, 0]

leader:
  model: forced_oscillator
  x0: [0, 0, 0.5, 0.2]
  damping: [0.1, 0.1]
  amplitude: [0.3, 0.2]
  frequency: [0.4, 0.25]
  phase: [0.0, 1.0]

plant:
  drift:
    model: damped_double_integrator
    damping: [0.2, 0.25]
  input_matrix:
    model: constant
    base: [1.0, 0.9]
  disturbance_matrix:
    model: constant
    base: [1, 1]

followers:
  - {id: 1, offset: [-8, 0, 0, 0], x0: [-4, 3, 0, 0]}
  - {id: 2, offset: [-4, 6, 0, 0], x0: [1, 9, 0.5, -0.5]}
  - id: 3
    offset: [4, 6, 0, 0]
    x0: [7, 2, -0.3, 0.4]
    disturbance:
      decay: 0.1
      channels:
        - [{kind: sin, amplitude: 0.05, frequency: 1.1}]
        - [{kind: cos, amplitude: 0.04, frequency: 0.7, phase: 0.3}]
  - {id: 4, offset: [8, 0, 0, 0], x0: [12, -3, 0, 1]}
  - {id: 5, offset: [0, -6, 0, 0], x0: [-2, -11, 1, 0]}

attacks:
  - target: 2
    start: 3.0
    decay: 0.2
    channels:
      - [{kind: sin, amplitude: 0.4, frequency: 0.9}]
      - [{kind: cos, amplitude: 0.3, frequency: 1.3, phase: 0.5}]
  - target: 5
    start: 5.0
    stop: 12.0
    channels:
      - [{kind: cos, amplitude: 0.2, frequency: 2.0}]
      - [{kind: sin, amplitude: 0.2, frequency: 0.5}]

control:
  u_bar: [20, 20]
  r: [0.1, 0.1]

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

learning:
  enabled: false
  replay: {stop: 6.0, capacity: 40, selection: informative}

deadline:
  t_p: 15.0
