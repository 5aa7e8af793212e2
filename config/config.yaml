# Configuration of the replication. Angles are in degrees *here only* (where the paper's
# numbers enter); the code converts them to radians at the boundary (replicate.config).
# Every interpretation of an unstated detail is explained in docs/assumptions.md.
# config/schema.yaml documents every key (unit, source, assumption id) and holds the
# defaults: a key left out here takes its schema default. The values that matter are stated
# here explicitly anyway; keys without a default (per-phase and per-experiment data) are
# required.

model:
  parameters: data/uarm2_parameters.csv   # Table I

# The "true plant" of the simulations. kind: nominal | scaled | payload.
# scaled multiplies masses, inertias and friction; payload adds a point mass at the tip.
plant:
  kind: nominal
  mass_scale: 1.0
  inertia_scale: 1.0
  friction_scale: 1.0
  payload_kg: 0.0

# Sampled-data simulation (A-SIM-1): controller period and RK4 substeps per period.
simulation:
  Ts: 0.005
  substeps: 5

# Pneumatic brakes: spring-damper about the engagement position (A-SIM-3).
brakes:
  stiffness_Nm_per_rad: 20.0
  damping_ratio: 0.2
  lag_s: 0.02

# Robustness study (issue 11): the plant family and the sensor/actuator effects, used only by
# the batched simulator; the paper-figure runs keep the plant section above. Every value and
# distribution is explained in docs/assumptions.md (A-ROB-1..12); each item has a switch.
robustness:
  parametric:                           # relative error per link (A-ROB-1)
    enabled: true
    m: {distribution: uniform, spread: 0.1}
    I: {distribution: uniform, spread: 0.2}
    lc: {distribution: uniform, spread: 0.1}
    F: {distribution: uniform, spread: 0.3}
  payload: {enabled: true, low_kg: 0.0, high_kg: 0.1}          # tip of link 3 (A-ROB-2)
  coulomb:                              # Fc_j tanh(dq_j / v_s) (A-ROB-3)
    enabled: true
    low_Nm: [0.0, 0.0, 0.0]
    high_Nm: [0.02, 0.02, 0.02]
    smoothing_deg_s: 0.3
  actuator: {enabled: true, alpha_V_per_Nm: 4.4, voltage_limit_V: 10.0}   # |tau| <= 2.27 N m
  dac: {enabled: true, bits: 13}        # A-ROB-5
  encoder: {enabled: true, counts_per_rev: 4000}                # A-ROB-6
  velocity: {estimator: filtered, cutoff_hz: 20.0}              # A-ROB-7
  noise: {enabled: false, std_counts: 0.5}                      # A-ROB-9
  delay: {enabled: true, samples: 1}                            # A-ROB-10
  divergence: {max_speed_deg_s: 1000.0, max_error_deg: 180.0,   # A-ROB-11
               max_uncontrolled_error_deg: 90.0}                # A-LOCK-6
  settling_band_deg: 1.0                                        # A-ROB-12
  study:                                # the Monte Carlo study (A-ROB-14, -15)
    plants: 64                          # the default run's modest study (1e4-1e5 on a cluster)
    shard_size: 64                      # plants per shard job (Snakemake scatter/gather)
    seed: 20040601                      # seed of the plant draws (A-ROB-8)
    band_plants: 64                     # the first plants drawn in the VI-C band figure
    item_plants: 16                     # the first plants of each item study
    item_studies:                       # the same plants, only these items on (A-ROB-15)
      parametric: [parametric, payload]
      friction: [coulomb]
      sensors_actuators: [actuator, dac, encoder, velocity, noise, delay]
  summary:                              # how the report reads the distributions (A-ROB-16)
    confidence: 0.95                    # Wilson interval of a claim's fraction of plants
    range_pct: [5.0, 95.0]              # the range given beside a number's median
    unchanged_fraction: 0.9             # "unchanged": nominal verdict on >= 90 % of plants

seed: 20040601   # fixed seed for every random check (certificate spot checks)

experiments:
  fully_actuated:             # Section VI-A, Figs. 2-5
    q0_deg: [0.0, 0.0, 0.0]
    qf_deg: [-20.0, 30.0, -30.0]
    durations_s: [3.4, 4.0, 4.0]
    t_end_s: 6.0
    disturbance:
      start_s: 2.0
      amplitude_Nm: [3.0, -2.0, 2.0]
      decay_per_s: [2.0, 2.0, 2.0]
      omega_rad_s: 12.566370614359172   # 4 pi
      time_base: absolute               # A-EXP-1
  underactuated:              # Section VI-B, Figs. 6-9 (configuration APA)
    q0_deg: [0.0, 0.0, 0.0]
    qf_deg: [20.0, 20.0, 20.0]
    phase1_durations_s: [1.0, 1.0]      # APA_u, q_c = [q2, q3]
    phase2_durations_s: [5.0, 5.0]      # APA_l, q_c = [q1, q3], joint 2 locked
    t_end_s: 8.0
    settle_tol_deg: 1.0                 # A-EXP-3: passive joint "has reached" the set point
    settle_tol_deg_s: 5.0
    disturbance:
      start_s: 0.3
      amplitude_Nm: [0.5, 0.0, -0.05]
      decay_per_s: [4.0, 0.0, 6.0]
      omega_rad_s: 12.566370614359172
      time_base: absolute
  fault_no_brakes:            # Section VI-C, Figs. 10-13
    q0_deg: [0.0, 0.0, 0.0]
    qf_deg: [20.0, 20.0, 20.0]
    durations_s: [4.0, 4.0, 4.0]
    fault_joint: 2
    fault_time_s: 2.5
    phase1_durations_s: [1.0, 1.0]      # A-EXP-4: APA phases after the fault
    phase2_durations_s: [5.0, 5.0]
    t_end_s: 10.0
    settle_tol_deg: 1.0
    settle_tol_deg_s: 5.0
  fault_brakes:               # Section VI-C, Figs. 14-17
    q0_deg: [0.0, 0.0, 0.0]
    qf_deg: [20.0, 20.0, 20.0]
    durations_s: [4.0, 4.0, 4.0]
    fault_joint: 2
    fault_time_s: 2.5
    brake_time_s: 1.0                   # t_f
    phase1_durations_s: [1.0, 1.0]
    phase2_durations_s: [5.0, 5.0]
    t_end_s: 10.0
    settle_tol_deg: 1.0
    settle_tol_deg_s: 5.0
  markov_fault:               # Section VII-C, Figs. 19-21
    q0_deg: [0.0, 0.0, 0.0]
    qf_deg: [20.0, 20.0, 20.0]
    durations_s: [4.0, 4.0, 4.0]
    fault_joint: 2
    fault_time_s: 4.0
    t_end_s: 10.0
    Ts: 0.02                            # the Markov design's sampling period (A-MJ-2)
    settle_tol_deg: 1.0
    settle_tol_deg_s: 5.0

game_theory:
  AAA:   {Q1: 1.0, Q2: 2.0, Q12: 0.0, R: 3.5, gamma: 1.9}
  APA_u: {Q1: 1.0, Q2: 4.0, Q12: 0.0, R: 3.5, gamma: 1.9}
  APA_l: {Q1: 1.0, Q2: 4.0, Q12: 0.0, R: 3.5, gamma: 1.9}

# Quasi-LPV H-infinity designs (Section IV, VI-A, VI-B); docs/assumptions.md (A-QLPV) and
# docs/quasi_lpv_gamma.md. Rates: deg/s for positions, deg/s^2 for the velocity parameter
# of APA_l (the key keeps the _deg_s suffix). APA_l's basis is printed with a duplicate;
# the duplicate is dropped as linearly dependent (A-QLPV-5). n_basis (the basis of N(rho))
# repeats basis, as in the paper (A-QLPV-4). The solver tolerances (solver_options, per
# phase) are left at their schema defaults (A-QLPV-10). The stored designs are certified
# over the joint-velocity box |dq_j| <= 60 deg/s (velocity mode vertices, A-QLPV-3: the
# largest |dq| of any run is 53.7 deg/s); the paper's zero-velocity design (125 LMIs) is
# made as the labelled variant results/gains/quasi_lpv/<phase>_zero_velocity.parquet.
# Solver: the project's interior-point method on the structured Schur complement
# (A-QLPV-13); CLARABEL, CLARABEL_DIRECT and SCS reach the same gamma, slower.
quasi_lpv:
  solver: SCHUR_IPM
  # Named readings of the design (issue 23; A-QLPV-16..18): units and weights of the errors
  # in z1 = C1 x and the bound k_max, overriding every phase below. The weighted readings'
  # bounds follow the at-rest sampled-data rule of A-QLPV-17
  # (replicate.studies.quasi_lpv_readings.bound.bound_rule; a test recomputes them).
  reading: position_degrees          # chosen by the rule of A-QLPV-16 (A-QLPV-18)
  readings:
    literal:
      description: "as printed: C1 = I on the errors in rad and rad/s, k_max = 0.1 / Ts = 20 (A-QLPV-6)"
    degrees:
      description: "errors in degrees in z (v = w = 180/pi), k_max by the at-rest rule at r = 0.5 (0.1, 0.2 out of reach at rest; 0.3, 0.4 infeasible over the box)"
      performance: {velocity_unit: deg, position_unit: deg}
      k_max: 3382.0
    position_degrees:
      description: "only the position error in degrees in z (w = 180/pi), k_max by the at-rest rule (r = 0.1)"
      performance: {position_unit: deg}
      k_max: 828.1
  AAA:
    scheduling: [q2_err, q3_err]
    box_deg: [[-30.0, 30.0], [-30.0, 30.0]]
    rate_deg_s: [50.0, 50.0]
    basis: [one, cos_rho1, cos_rho2]
    n_basis: [one, cos_rho1, cos_rho2]
    L: 5
    xn_iterations: 2
    velocity: {mode: vertices, bound_deg_s: [60.0, 60.0, 60.0]}  # A-QLPV-3: dq in A(rho)
    design_q_deg: [0.0, 0.0, 0.0]   # A-QLPV-2: q = design_q + rho (scheduled joints)
    k_max: 20.0                     # A-QLPV-6: ||K(rho)|| <= k_max = 0.1 / Ts; null = no bound
    infimum_k_max: 1.0e+6           # bound used to approach the unbounded-gain infimum
    backoff: 0.01                   # certified gamma = (1 + backoff) * X-N optimum
    lmi_margin: 1.0e-7              # strict LMIs as <= -lmi_margin I
    xn_rtol: 1.0e-4                 # X-N stops when gamma changes less than this
    certificate: {refine: 4, random_points: 200}   # check grid 4x finer + random points
    Ts_s: 0.005                     # sampled-data check period (= simulation.Ts)
  APA_u:                            # the replication's choices as in AAA
    scheduling: [q2_err, q3_err]
    box_deg: [[-30.0, 30.0], [-30.0, 30.0]]
    rate_deg_s: [50.0, 50.0]
    basis: [one, cos_rho1, cos_rho2]
    n_basis: [one, cos_rho1, cos_rho2]
    L: 5
    xn_iterations: 2
    velocity: {mode: vertices, bound_deg_s: [60.0, 60.0, 60.0]}
    design_q_deg: [0.0, 0.0, 0.0]
    k_max: 20.0
    infimum_k_max: 1.0e+6
    backoff: 0.01
    lmi_margin: 1.0e-7
    xn_rtol: 1.0e-4
    certificate: {refine: 4, random_points: 200}
    Ts_s: 0.005
  APA_l:                            # the replication's choices as in AAA
    scheduling: [q3_err, dq3_err]
    box_deg: [[-30.0, 30.0], [-50.0, 50.0]]
    rate_deg_s: [50.0, 30.0]
    basis: [one, cos_rho1, cos_rho1]
    n_basis: [one, cos_rho1, cos_rho1]
    L: 5
    xn_iterations: 2
    velocity: {mode: vertices, bound_deg_s: [60.0, 60.0, 60.0]}
    design_q_deg: [0.0, 0.0, 0.0]
    k_max: 20.0
    infimum_k_max: 1.0e+6
    backoff: 0.01
    lmi_margin: 1.0e-7
    xn_rtol: 1.0e-4
    certificate: {refine: 4, random_points: 200}
    Ts_s: 0.005

markov:
  Ts: 0.02                              # ZOH sampling period of the design (A-MJ-2)
  transition: data/markov_transition.csv
  points_deg: [5.0, 15.0]               # Table III: one linearization point per area
  area_boundary_deg: 10.0               # areas of each joint: q < 10 deg / q >= 10 deg
  gamma_bisection_tol: 0.01             # relative: stop when hi - lo <= tol * hi
  gamma_max: 1000.0                     # upper end of the bisection (must be feasible)
  riccati_tol: 1.0e-10                  # value iteration: max|dX| <= tol * max(1, max|X|)
  riccati_max_iter: 20000
  pd_discretization: sampled            # sampled: A = Ad - Bd K; continuous: ZOH of A - B K
  performance_output: torque            # torque: z = [e; tau]; input: z = [e; u]
  padding: hold                         # joints outside q_c: hold (A diagonal 1) | zero
  sign: consistent                      # consistent: tau = u - K e | printed: +M^-1 K_P (A-MJ-1)
  disturbance_scale: 1.0                # W = s B (eq. (36): s = 1; A-MJ-5)
  design_parameters: data/uarm2_parameters.csv   # arm of the design model (Table I)
  reading: paper                        # the reading stored at results/gains/markov/uarm2.parquet
  # Named readings (A-MJ-12): each overrides some of the settings above. The default one
  # (reading) is the workflow's Markov design; the others are compared with it in
  # results/tables/markov_readings.csv. Every controller faces the same plant (Table I).
  readings:
    paper:
      description: "the paper's conventions as read here: consistent sign, PD at the samples, z = [e; tau], hold padding, printed PD gains, Table I"
    toolbox:
      description: "the authors' toolbox data: printed sign, PD closed before the ZOH, z = [e; u], hold padding, toolbox PD gains, toolbox inertias and no friction"
      sign: printed
      pd_discretization: continuous
      performance_output: input
      pd_gains: &toolbox_pd_gains
        AAA:
          KP: [[0.5, 0.0, 0.0], [0.0, 0.5, 0.0], [0.0, 0.0, 0.5]]
          KD: [[0.02, 0.0, 0.0], [0.0, 0.02, 0.0], [0.0, 0.0, 0.02]]
        APA_u:
          KP: [[-1.0, 0.0], [0.0, 0.7]]
          KD: [[-0.05, 0.0], [0.0, 0.05]]
        APA_l:
          KP: [[1.2, 0.0], [0.0, 0.3]]
          KD: [[-0.057, 0.0], [-0.009, 0.010]]   # not given: fitted to the toolbox data (A-MJ-11)
      design_parameters: data/uarm2_parameters_toolbox.csv
    toolbox_table1:
      description: "the toolbox conventions and PD gains on Table I's arm (isolates the effect of inertias and friction)"
      sign: printed
      pd_discretization: continuous
      performance_output: input
      pd_gains: *toolbox_pd_gains
    paper_input:
      description: "the paper reading with z = [e; u] (the VII-B normalisation C'D = 0) instead of z = [e; tau]"
      performance_output: input
    zero_padding:
      description: "the paper reading with zero padding (the literal 'lines and columns of zeros')"
      padding: zero
  pd_gains:
    AAA:
      KP: [[0.2, 0.0, 0.0], [0.0, 0.15, 0.0], [0.0, 0.0, 0.12]]
      KD: [[0.02, 0.0, 0.0], [0.0, 0.02, 0.0], [0.0, 0.0, 0.02]]
    APA_u:
      KP: [[-0.66, -0.03], [-0.04, 0.33]]
      KD: [[-0.07, -0.01], [-0.04, 0.06]]
    APA_l:
      KP: [[1.25, 0.19], [0.06, 0.29]]
      KD: [[0.27, 0.02], [0.01, 0.01]]

figures:
  # shared by every figure (A-FIG-1); font_size in pt, line_width in pt
  style:
    width_in: 3.5
    height_in: 2.6
    dpi: 150
    font_size: 7.0
    line_width: 1.0
  # per-figure options; changing one reruns only that figure's rule. Keys (all optional):
  # xlim/ylim: [low, high]; show_reference, show_events, legend: true/false; title: text;
  # width_in/height_in: override the style's size (Fig. 18 defaults to 7.0 x 4.6 in).
  fig02: {}
  fig03: {}
  fig04: {}
  fig05: {}
  fig06: {}
  fig07: {}
  fig08: {}
  fig09: {}
  fig10: {}
  fig11: {}
  fig12: {}
  fig13: {}
  fig14: {}
  fig15: {}
  fig16: {}
  fig17: {}
  fig18: {}
  fig19: {}
  fig20: {}
  fig21: {}

# The L2-gain check (issue 12, A-L2-1..8): every design's empirical gain on the simulated arm
# (and the Markov design's on its MJLS) beside its certified gamma. The estimator's budget
# (horizon, levels, iterations) sets its cost: python benchmarks/l2gain.py.
l2gain:
  estimator: {iterations: 1, linear_iterations: 30, rtol: 1.0e-6, chirp_band_hz: [0.05, 20.0]}
  arm:
    horizon_s: 2.0                    # disturbance on [0, 2) s of each phase's scenario
    tail_s: 0.5
    markov_horizon_s: 4.5             # VII-C: the fault at 4 s is inside the horizon
    markov_tail_s: 0.5
    amplitudes_Nm: [0.003, 0.03, 0.3] # RMS disturbance torque levels (VI-A's peak ~0.05 N m)
    jacobian_step_s: 0.1              # Jacobians every 0.1 s, interpolated in between
    jacobian_dense_s: 0.1
    fd_step: 1.0e-6
    diagnose: {refine: 5, brake_stiffness_factor: 100.0, brake_lag_factor: 0.025}
  mjls: {horizon_steps: 250, tail_steps: 50, initial_mode: 1}

compare:
  reference_dir: data/reference   # transcribed paper numbers, claims, explanations
  rel_tol: 0.10        # a reproduced number "matches" within 10 % of the paper's (A-CMP-11)
  energy_method: left  # Table IV's integral: left Riemann sum, exact for the ZOH torque (A-CMP-1)
  claim_params: {}     # overrides of claim parameters of data/reference/claims.csv (by claim id)

# The sensitivity study of the unstated choices (snakemake --cores 2 sensitivity).
sensitivity:
  registry: docs/choices.yaml
  choices: all

# Verdicts over our own choices (issue 21; snakemake --cores 2 verdicts, outside the default
# run; A-VER-1..6): every claim on the first `plants` robustness plants under every
# combination of the readings and lock rules below (null: every one).
verdicts:
  plants: 32
  shard_size: 32                        # plants per evaluation job (A-VER-3)
  quasi_lpv_readings: null
  lock_rules: null
  markov_readings: null
  sensitivity_variants: auto            # the fractional axis (A-VER-2): auto, [] or variant names

# A fault in any joint (issue 15; snakemake --cores 2 general_faults, outside the default run;
# A-GF-1..8). The PD gains (zero) and game-theory weights (APA's) of the new phases PAA_u,
# PAA_l, AAP_u, AAP_l take their schema defaults.
general_faults:
  quasi_lpv:   # rho by the paper's APA rules (A-GF-7); other keys: lpv_phase defaults (60 deg/s vertices)
    PAA_u: {scheduling: [q3_err, dq3_err], box_deg: [[-30.0, 30.0], [-50.0, 50.0]], rate_deg_s: [50.0, 30.0], basis: [one, cos_rho1, cos_rho1], n_basis: [one, cos_rho1, cos_rho1], L: 5, xn_iterations: 2}
    PAA_l: {scheduling: [q2_err, q3_err], box_deg: [[-30.0, 30.0], [-30.0, 30.0]], rate_deg_s: [50.0, 50.0], basis: [one, cos_rho1, cos_rho2], n_basis: [one, cos_rho1, cos_rho2], L: 5, xn_iterations: 2}
    AAP_u: {scheduling: [q2_err, q3_err], box_deg: [[-30.0, 30.0], [-30.0, 30.0]], rate_deg_s: [50.0, 50.0], basis: [one, cos_rho1, cos_rho2], n_basis: [one, cos_rho1, cos_rho2], L: 5, xn_iterations: 2}
    AAP_l: {scheduling: [q2_err, dq2_err], box_deg: [[-30.0, 30.0], [-50.0, 50.0]], rate_deg_s: [50.0, 30.0], basis: [one, cos_rho1, cos_rho1], n_basis: [one, cos_rho1, cos_rho1], L: 5, xn_iterations: 2}
  markov:
    transition: data/markov_transition_general.csv   # 56 x 56, eq. (37) generalised (A-GF-2)
    lmi_lumped: true                                  # LMI check on the exact 28-mode reduction
  divergence: {max_error_deg: 180.0, max_speed_deg_s: 1000.0}   # torque off beyond (A-GF-6)
