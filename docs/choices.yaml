# Registry of the unstated choices that can vary (the sensitivity study, issue 14).
#
# Beside the assumptions register (docs/assumptions.md): every choice there with a numeric or
# discrete alternative, the configuration key(s) it sets, its default and its alternatives, and
# the reason for that range. The ranges come from the paper, physics or common practice, never
# from what would match the paper: each reason says where its range comes from.
#
# keys: dotted configuration keys; '*' stands for every key at that level (the three phases,
# say). Keys under compare.claim_params.<claim id> name a parameter of a claim of
# data/reference/claims.csv. A variant sets every key of its choice to one alternative and
# nothing else (replicate.studies.sensitivity.registry). labels: optional names of the alternatives in paths.

choices:
  # --- quasi-LPV design (Section IV) --------------------------------------------------------
  - id: qlpv_k_max
    assumption: A-QLPV-17
    keys: quasi_lpv.readings.position_degrees.k_max
    default: 828.1
    alternatives: [808.5, 1003.0]
    reason: >
      The bound of the default reading (A-QLPV-18) is the largest whose design at rest keeps
      |lambda| Ts <= 0.1 (Ts = 5 ms), the common rule of thumb for a sampled-data loop to behave
      like its continuous design; the upper alternative is the same rule at 0.2 (a factor 2, the
      usual looser statement of that rule; replicate.studies.quasi_lpv_readings.bound.bound_at).
      The rule at 0.05 (741.5) and at 0.075 (779.4) gives an AAA design that is infeasible over
      the velocity box (SCHUR_IPM 'numerical_error' with the gap diverging, as A-QLPV-17 records
      for the degrees reading at 0.3 and 0.4), so by A-QLPV-17's clause it is no bound of the
      rule; the lower alternative is the rule at 0.09 (808.5), the nearest ratio below the default
      on a 0.01 grid, which is feasible (gamma 3.275, certified). The reading overrides
      quasi_lpv.<phase>.k_max, which no longer moves the default designs.
  - id: qlpv_design_q
    assumption: A-QLPV-2
    keys: quasi_lpv.*.design_q_deg
    default: [0.0, 0.0, 0.0]
    alternatives: [[10.0, 10.0, 10.0], [20.0, 20.0, 20.0]]
    labels: [mid, final]
    reason: >
      The paper does not say where M and C are evaluated for the joints outside rho; the
      experiments move every joint between 0 and 20 deg (Section VI), so the middle and the end
      of that range are the other natural design points.
  - id: qlpv_apa_l_basis
    assumption: A-QLPV-5
    keys: [quasi_lpv.APA_l.basis, quasi_lpv.APA_l.n_basis]
    default: [one, cos_rho1, cos_rho1]
    alternatives: [[one, cos_rho1, sin_rho1], [one, cos_rho1, cos_rho2]]
    labels: [sin_rho1, cos_rho2]
    reason: >
      The printed basis of APA_l repeats cos(rho1); the two readings of the misprint are a
      sine of the same parameter, or cos(rho2) as in the AAA and APA_u bases printed beside it
      (Section VI-B).
  - id: qlpv_velocity_mode
    assumption: A-QLPV-3
    keys: quasi_lpv.*.velocity.mode
    default: vertices
    alternatives: [zero]
    reason: >
      A(rho) depends on the joint velocity through C(q, dq); the paper's 125 LMIs freeze it at
      zero (zero), the default certifies the design over the velocity box the runs visit
      (vertices). The two are the only readings of the paper's LMI count and of its claim.
  # --- brakes (Section VI-C) ----------------------------------------------------------------
  - id: brake_stiffness
    assumption: A-SIM-3
    keys: brakes.stiffness_Nm_per_rad
    default: 20.0
    alternatives: [10.0, 40.0]
    reason: >
      The paper gives no brake model; the default stiffness was set to give the "oscillations
      ... at least 1 s" of Section VI-C. A factor 2 either side keeps the oscillation period
      within the same order (it scales as 1/sqrt(k)).
  - id: brake_damping
    assumption: A-SIM-3
    keys: brakes.damping_ratio
    default: 0.2
    alternatives: [0.1, 0.4]
    reason: >
      A lightly damped friction brake (damping ratio 0.1-0.4 is the usual range of
      spring-damper models of friction brakes); the paper says only that the joints oscillate.
  - id: brake_lag
    assumption: A-SIM-3
    keys: brakes.lag_s
    default: 0.02
    alternatives: [0.01, 0.05]
    reason: >
      Pressure-build-up time of a pneumatic brake: solenoid valves and short lines give
      10-50 ms; the paper does not state it.
  # --- sampled-data simulation ----------------------------------------------------------------
  - id: control_period
    assumption: A-SIM-1
    keys: simulation.Ts
    default: 0.005
    alternatives: [0.0025, 0.01]
    reason: >
      The control period of the real setup is not stated (a Servo-To-Go board driven from
      MATLAB); 100-400 Hz are the usual rates of such setups. Each must divide every run's
      duration and keep Ts/substeps <= 2 ms (checked).
  - id: rk4_substeps
    assumption: A-SIM-1
    keys: simulation.substeps
    default: 5
    alternatives: [3, 10]
    reason: >
      Integration accuracy only (the plant is the same); 3 is the fewest that keeps the step
      <= 2 ms for the brake dynamics, 10 halves the step again.
  # --- experiments (Sections VI-VII) -----------------------------------------------------------
  - id: disturbance_time_base
    assumption: A-EXP-1
    keys: [experiments.fully_actuated.disturbance.time_base,
           experiments.underactuated.disturbance.time_base]
    default: absolute
    alternatives: [shifted]
    reason: >
      The two readings of "tau_d = 3 e^{-2t} sin(4 pi t) ... starting at 2.0 s": the exponential
      measured from t = 0 or from the start of the disturbance (Section VI-A, VI-B).
  - id: fault_run_length
    assumption: A-EXP-5
    keys: [experiments.fault_no_brakes.t_end_s, experiments.fault_brakes.t_end_s,
           experiments.markov_fault.t_end_s]
    default: 10.0
    alternatives: [9.5, 12.0]
    reason: >
      The length over which Table IV integrates the torque is unstated. 9.5 s is the shortest
      run that still contains the whole reconfiguration of every fault run (the last quintic of
      the braked runs arrives at 9.5 s); 12 s adds the same margin as the default on the other
      side.
  - id: settle_tolerance
    assumption: A-EXP-3
    keys: experiments.*.settle_tol_deg
    default: 1.0
    alternatives: [0.5, 2.0]
    reason: >
      When the passive joint "has reached" its set point (Section VI-B) is not quantified;
      half a degree to two degrees spans the encoder-level to the visibly-arrived readings.
  - id: settle_rate_tolerance
    assumption: A-EXP-3
    keys: experiments.*.settle_tol_deg_s
    default: 5.0
    alternatives: [2.5, 10.0]
    reason: >
      The velocity part of "has reached": a factor 2 either side of the default.
  - id: lock_rule
    assumption: A-LOCK-1
    keys: experiments.*.lock_rule
    default: tolerance
    alternatives: [timeout, velocity, retry]
    reason: >
      When the passive joint "has reached" its set point and is locked (Section III) is not
      stated; the alternatives are the other readings issue 20 names: a timeout after the
      reference has arrived (A-LOCK-2), the joint at rest (A-LOCK-3), and VII-A's switching
      between APA_u and APA_l until the joint is on target (A-LOCK-4).
  # --- Markov-jump design (Section VII) --------------------------------------------------------
  - id: markov_padding
    assumption: A-MJ-3
    keys: markov.padding
    default: hold
    alternatives: [zero]
    reason: >
      "lines and columns of zeros" for the joints outside q_c read literally (zero) against the
      authors' toolbox data (hold, the default).
  - id: markov_sampling_period
    assumption: A-MJ-2
    keys: [markov.Ts, experiments.markov_fault.Ts]
    default: 0.02
    alternatives: [0.01, 0.04]
    reason: >
      The design's sampling period is not stated; 0.02 s is inferred from the authors' data; a
      factor 2 either side (the run uses the design's period).
  - id: markov_pd_order
    assumption: A-MJ-2
    keys: markov.pd_discretization
    default: sampled
    alternatives: [continuous]
    reason: >
      The PD closed before (continuous, the printed order) or after (sampled) the zero-order
      hold.
  - id: markov_performance_output
    assumption: A-MJ-10
    keys: markov.performance_output
    default: torque
    alternatives: [input]
    reason: >
      z = [e; tau] as Section VII-B's torque weighting, or z = [e; u] as in the authors'
      toolbox data.
  - id: markov_w_scale
    assumption: A-MJ-5
    keys: markov.disturbance_scale
    default: 1.0
    alternatives: [0.22727272727272727, 4.4]
    labels: [per_volt, volt_per_torque]
    reason: >
      W = s B with s = 1 as eq. (36) prints it. The only physical constant of the setup that
      could scale the disturbance channel is the amplifier's alpha = 4.4 V/(N m) (Section VI):
      a disturbance counted in volts (s = 1/alpha) or torque counted per volt (s = alpha).
      Not chosen to reach the paper's gamma = 10 (that would need s ~ 9.2, A-MJ-5).
  # --- comparison with the paper ---------------------------------------------------------------
  - id: energy_rule
    assumption: A-CMP-1
    keys: compare.energy_method
    default: left
    alternatives: [trapezoid]
    reason: >
      The integration rule of Table IV's energy: exact for the zero-order-hold torque (left) or
      the trapezoidal rule a reader of sampled data would use.
  - id: match_tolerance
    assumption: A-CMP-11
    keys: compare.rel_tol
    default: 0.10
    alternatives: [0.05, 0.20]
    reason: >
      When a reproduced number "matches" the paper's: 5-20 % brackets the precision with which
      numbers are read off the paper's figures and rounded in its text.
  - id: claim_VIA1_band
    assumption: A-CMP-3
    keys: compare.claim_params.C-VIA-1.band_deg
    default: 0.5
    alternatives: [0.25, 1.0]
    reason: >
      The band within which a joint "has rejected" the disturbance (VI-A): a factor 2 either
      side of the default, about the size of the figures' line width.
  - id: claim_VIB4_hysteresis
    assumption: A-CMP-6
    keys: compare.claim_params.C-VIB-4.hysteresis_deg
    default: 0.1
    alternatives: [0.05, 0.2]
    reason: >
      The smallest swing that counts as an oscillation of joint 3 (VI-B): a factor 2 either
      side of the default.
  - id: claim_VIC1_threshold
    assumption: A-CMP-7
    keys: [compare.claim_params.C-VIC-1.verdict.value,
           compare.claim_params.C-VIIC-1.verdict.value]
    default: 2.0
    alternatives: [1.0, 4.0]
    reason: >
      How close to the set point counts as "reached" (VI-C, VII-C): a factor 2 either side of
      the default 2 deg.
  - id: claim_VIC2_band
    assumption: A-CMP-8
    keys: compare.claim_params.C-VIC-2.rel_band
    default: 0.1
    alternatives: [0.05, 0.2]
    reason: >
      The fraction of its peak below which the brake oscillation "has subsided": a factor 2
      either side of the default.
  - id: claim_VIC3_window
    assumption: A-CMP-9
    keys: compare.claim_params.C-VIC-3.window_s
    default: 0.5
    alternatives: [0.25, 1.0]
    reason: >
      The time after the brakes release in which the restart torque is measured: a factor 2
      either side of the default.
  - id: claim_VIIC2_window
    assumption: A-CMP-10
    keys: compare.claim_params.C-VIIC-2.window_s
    default: 0.5
    alternatives: [0.25, 1.0]
    reason: >
      The time after the fault in which the torque rate is measured (VII-C): a factor 2 either
      side of the default.
