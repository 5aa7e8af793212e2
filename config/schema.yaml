$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  Configuration of the replication of Siqueira & Terra (2004), and the one registry of its
  defaults and documentation: every key has a description, and every key that is not
  required has a default, filled in by snakemake.utils.validate (set_default=True) when the
  key is absent. Angles are in degrees here only; the code converts them to radians.
  Structural rules live here; semantic rules (a stochastic transition matrix, an inverted
  box, R < gamma^2 I, ...) are checked by replicate.config.check_config before any rule runs.
  Assumption ids (A-...) refer to docs/assumptions.md.
type: object
additionalProperties: false
required: [experiments, game_theory, quasi_lpv, markov]

$defs:
  vec3:
    description: Three numbers, one per joint (joints 1, 2, 3).
    type: array
    items: {type: number, description: The value for one joint.}
    minItems: 3
    maxItems: 3
  vec2:
    description: >
      Two numbers: a [low, high] range, or one value per controlled joint of an
      underactuated phase.
    type: array
    items: {type: number, description: One of the two values.}
    minItems: 2
    maxItems: 2
  positive:
    description: A number > 0.
    type: number
    exclusiveMinimum: 0
  matrix:
    description: A matrix as a list of rows.
    type: array
    items:
      description: One row of the matrix.
      type: array
      items: {type: number, description: One entry of the matrix.}
  disturbance:
    description: >
      Exogenous joint torque tau_d,j(t) = a_j exp(-lambda_j s) sin(omega t) for t >= start_s,
      zero before (Section VI-A, VI-B; A-EXP-1, A-EXP-2).
    type: object
    additionalProperties: false
    required: [start_s, amplitude_Nm, decay_per_s]
    properties:
      start_s:
        description: Time the disturbance starts, s (VI-A 2.0 s, VI-B 0.3 s).
        type: number
        minimum: 0
      amplitude_Nm:
        $ref: "#/$defs/vec3"
        description: Amplitude a_j per joint, N m (VI-B acts on joints 1 and 3, A-EXP-2).
      decay_per_s:
        $ref: "#/$defs/vec3"
        description: Decay rate lambda_j of the exponential per joint, 1/s.
      omega_rad_s:
        $ref: "#/$defs/positive"
        description: Angular frequency of the sine, rad/s (the paper's sin(4 pi t), 4 pi).
        default: 12.566370614359172
      time_base:
        description: >
          Origin s of the exponential: absolute, s = t (gives the paper's 40 % / 30 %
          disturbance-to-torque ratio), or shifted, s = t - start_s (A-EXP-1).
        enum: [absolute, shifted]
        default: absolute
  relative_error:
    description: >
      A relative parameter error: uniform on [-spread, spread], or normal with standard
      deviation spread truncated at 3 standard deviations (A-ROB-1).
    type: object
    additionalProperties: false
    required: [distribution, spread]
    properties:
      distribution:
        description: uniform or normal.
        enum: [uniform, normal]
      spread:
        description: Half-width (uniform) or standard deviation (normal), as a fraction of the nominal value.
        type: number
        minimum: 0
  gt_phase:
    description: >
      Weights and attenuation level of the game-theory design of one phase, all diagonal
      (scalar x identity) (Section V, eq. (21)-(26); A-GT-1). Phase-specific: no defaults.
    type: object
    additionalProperties: false
    required: [Q1, Q2, Q12, R, gamma]
    properties:
      Q1:
        $ref: "#/$defs/positive"
        description: Weight Q1 (x I) of the position error in Q = [Q1'Q1, Q12; Q12', Q2'Q2] (eq. (25)).
      Q2:
        $ref: "#/$defs/positive"
        description: Weight Q2 (x I) of the velocity error in Q of eq. (25).
      Q12:
        description: Cross weight Q12 (x I) of eq. (25); K = Q1 Q2 - Q12 must be > 0.
        type: number
      R:
        $ref: "#/$defs/positive"
        description: Control weight R (x I); must satisfy R < gamma^2 I (eq. (24)).
      gamma:
        $ref: "#/$defs/positive"
        description: >
          Attenuation level gamma; with diagonal weights it does not enter the torque, only
          R < gamma^2 I (A-GT-1).
  lpv_basis:
    description: >
      Basis functions by name: one, cos_rhoK or sin_rhoK (K = 1-based index of the
      scheduling parameter); a repeated name is dropped as linearly dependent (A-QLPV-5).
    type: array
    items:
      description: One basis function.
      type: string
      pattern: "^(one|(cos|sin)_rho[1-9][0-9]*)$"
    minItems: 1
  lpv_phase:
    description: >
      Quasi-LPV H-infinity design of one phase (Section IV; A-QLPV-1..12). The scheduling,
      box, rates, bases, grid and X-N passes are the paper's per-phase data and required;
      the other keys are the replication's choices, with defaults.
    type: object
    additionalProperties: false
    required: [scheduling, box_deg, rate_deg_s, basis, n_basis, L, xn_iterations]
    properties:
      scheduling:
        description: >
          Scheduling parameters rho: position errors q~j (qJ_err) or velocity errors
          (dqJ_err) of the joints (Section VI-A, VI-B; A-QLPV-2).
        type: array
        items:
          description: One scheduling parameter.
          enum: [q1_err, q2_err, q3_err, dq1_err, dq2_err, dq3_err]
        minItems: 1
      box_deg:
        description: >
          Parameter box P, one [low, high] per scheduling parameter: deg for a position
          error, deg/s for a velocity error (Section VI; A-QLPV-7, A-QLPV-8).
        type: array
        items:
          $ref: "#/$defs/vec2"
          description: The [low, high] range of one scheduling parameter.
        minItems: 1
      rate_deg_s:
        description: >
          Rate bounds |d rho_i/dt| <= nu_i, one per scheduling parameter: deg/s for a position
          error, deg/s^2 for a velocity error (APA_l) despite the key's suffix (A-QLPV-7).
        type: array
        items:
          $ref: "#/$defs/positive"
          description: The rate bound of one scheduling parameter.
        minItems: 1
      basis:
        $ref: "#/$defs/lpv_basis"
        description: >
          Basis f_i of X(rho) = sum_i f_i(rho) X_i as printed (Section VI-A, VI-B; APA_l's
          duplicate is dropped, A-QLPV-5).
      n_basis:
        $ref: "#/$defs/lpv_basis"
        description: >
          Basis g_i of N(rho) = sum_i g_i(rho) N_i (A-QLPV-4); the paper uses the basis of
          X, so config.yaml repeats basis here. Required: a schema default cannot refer to
          another key.
      L:
        description: >
          Grid points per scheduling dimension: the LMIs are imposed at L^m grid points
          ((2^m + 1) L^m = 125 LMIs for m = 2, L = 5; Section VI-A).
        type: integer
        minimum: 2
      xn_iterations:
        description: >
          Maximum number of X-N passes of steps 1-3 of Section IV ("after two iterations
          X-N"; A-QLPV-9).
        type: integer
        minimum: 0
      velocity:
        description: How A(rho) depends on the joint velocity through C(q, dq) (A-QLPV-3).
        type: object
        additionalProperties: false
        default: {}
        properties:
          mode:
            description: >
              vertices: the LMIs at every vertex of the velocity box (exact, A is affine in
              dq; the stored, certified designs); zero: dq = 0 on the non-scheduled joints
              (the paper's LMI count, no certificate for the Coriolis terms; always made as
              the zero_velocity variant) (A-QLPV-3).
            enum: [zero, vertices]
            default: vertices
          bound_deg_s:
            $ref: "#/$defs/vec3"
            description: >
              Velocity box |dq_j| <= bound per joint, deg/s, used by the vertices mode and by
              the velocity-box certificate; 60 covers the largest |dq| of the runs, 53.7
              deg/s, with a margin (A-QLPV-3, A-QLPV-11).
            default: [60.0, 60.0, 60.0]
      design_q_deg:
        $ref: "#/$defs/vec3"
        description: >
          Joint positions at design time, deg: q = design_q + rho on the scheduled joints,
          i.e. the reference is taken as 0 (A-QLPV-2).
        default: [0.0, 0.0, 0.0]
      k_max:
        description: >
          Gain bound ||K(rho)|| <= k_max, 1/s (rad/s^2 per rad/s and per rad), imposed as
          X(rho) >= I / k_max; 20 = 0.1 / Ts keeps the sampled loop close to the design;
          null = no bound (A-QLPV-6).
        oneOf:
          - {$ref: "#/$defs/positive"}
          - {type: "null"}
        default: 20.0
      infimum_k_max:
        $ref: "#/$defs/positive"
        description: >
          Gain bound of the step-1 solve that approximates the unbounded-gain infimum
          gamma_infimum, 1/s; must be >= k_max (A-QLPV-6).
        default: 1.0e+6
      backoff:
        $ref: "#/$defs/positive"
        description: Relative back-off of the certified level, gamma = (1 + backoff) x the X-N optimum (A-QLPV-9).
        default: 0.01
      lmi_margin:
        description: Margin of the strict LMIs, (12) < 0 imposed as (12) <= -lmi_margin I (A-QLPV-10).
        type: number
        minimum: 0
        default: 1.0e-7
      xn_rtol:
        description: >
          Relative change of gamma below which an X-N step counts as unchanged and the
          iteration stops (A-QLPV-9).
        type: number
        minimum: 0
        default: 1.0e-4
      certificate:
        description: Check of (12) at the stored X, N, gamma beyond the design grid (A-QLPV-11).
        type: object
        additionalProperties: false
        default: {}
        properties:
          refine:
            description: The check grid is refine times finer than the design grid (4 gives 17 x 17 for L = 5).
            type: integer
            minimum: 1
            default: 4
          random_points:
            description: Number of extra check points drawn uniformly from the box with the configured seed.
            type: integer
            minimum: 0
            default: 200
      Ts_s:
        $ref: "#/$defs/positive"
        description: >
          Sampling period of the sampled-data check of the stored controller, s (= simulation.Ts;
          A-QLPV-6).
        default: 0.005
      solver_options:
        description: >
          Options handed to the LMI solver, per solver; only those of quasi_lpv.solver are
          used (CLARABEL_DIRECT takes those of CLARABEL) (A-QLPV-10, A-QLPV-13).
        type: object
        additionalProperties: false
        default: {}
        properties:
          SCHUR_IPM:
            description: >
              Settings of the project's homogeneous self-dual interior-point method on the
              structured Schur complement (replicate.theory.hsd_ipm; A-QLPV-13). The
              residuals and gaps are defined as Clarabel's.
            type: object
            additionalProperties: false
            default: {}
            properties:
              tol_gap_abs:
                $ref: "#/$defs/positive"
                description: Absolute duality-gap tolerance |pcost - dcost|.
                default: 1.0e-6
              tol_gap_rel:
                $ref: "#/$defs/positive"
                description: Relative duality-gap tolerance, |pcost - dcost| / max(1, min(|pcost|, |dcost|)).
                default: 1.0e-6
              tol_feas:
                $ref: "#/$defs/positive"
                description: Primal and dual residual tolerance (infinity norms, relative to the data and iterate norms).
                default: 1.0e-7
              tol_infeas:
                $ref: "#/$defs/positive"
                description: Tolerance of an infeasibility certificate, ||G'z|| <= tol (-h'z) or ||Gx + s|| <= tol (-c'x).
                default: 1.0e-8
              max_iter:
                description: Iteration limit of the interior-point method.
                type: integer
                minimum: 1
                default: 100
              reduced_tol_feas:
                $ref: "#/$defs/positive"
                description: >
                  Dual residual accepted when the iteration stalls with the primal residual
                  within tol_feas (status optimal_inaccurate, recorded in the gains metadata;
                  Clarabel's reduced tolerance, A-QLPV-13).
                default: 1.0e-4
              reduced_tol_gap_abs:
                $ref: "#/$defs/positive"
                description: Absolute gap accepted with optimal_inaccurate (Clarabel's reduced tolerance).
                default: 5.0e-5
              reduced_tol_gap_rel:
                $ref: "#/$defs/positive"
                description: Relative gap accepted with optimal_inaccurate (Clarabel's reduced tolerance).
                default: 5.0e-5
          CLARABEL:
            description: >
              Clarabel settings; further Clarabel settings may be added. Clarabel's own 1e-8
              tolerances stall a digit short ("AlmostSolved") on these LMIs (A-QLPV-10).
            type: object
            default: {}
            properties:
              tol_gap_abs:
                $ref: "#/$defs/positive"
                description: Absolute duality-gap tolerance.
                default: 1.0e-6
              tol_gap_rel:
                $ref: "#/$defs/positive"
                description: Relative duality-gap tolerance.
                default: 1.0e-6
              tol_feas:
                $ref: "#/$defs/positive"
                description: Primal and dual feasibility tolerance.
                default: 1.0e-7
              max_iter:
                description: Iteration limit of the interior-point method.
                type: integer
                minimum: 1
                default: 200
          SCS:
            description: SCS settings; further SCS settings may be added (A-QLPV-10).
            type: object
            default: {}
            properties:
              eps_abs:
                $ref: "#/$defs/positive"
                description: Absolute convergence tolerance.
                default: 1.0e-7
              eps_rel:
                $ref: "#/$defs/positive"
                description: Relative convergence tolerance.
                default: 1.0e-7
              max_iters:
                description: Iteration limit.
                type: integer
                minimum: 1
                default: 200000
  pd_pair:
    description: >
      Preliminary PD gains of one configuration, tau = u - K_P e_c - K_D de_c (Section VII;
      sign convention A-MJ-1); rows: active joints, columns: controlled joints q_c.
    type: object
    additionalProperties: false
    required: [KP, KD]
    properties:
      KP:
        $ref: "#/$defs/matrix"
        description: Proportional gain K_P, N m/rad (3 x 3 for AAA, 2 x 2 for APA_u and APA_l).
      KD:
        $ref: "#/$defs/matrix"
        description: Derivative gain K_D, N m s/rad (same shape as KP).
  figure_options:
    description: >
      Options of one figure of Figs. 2-21; changing them reruns only that figure (A-REL-4).
      An absent key means: axis limits automatic, no title, the style's size.
    type: object
    additionalProperties: false
    properties: &figure_option_properties
      xlim:
        $ref: "#/$defs/vec2"
        description: Time-axis range [low, high], s; absent = the run's time span (not used by Fig. 18).
      ylim:
        $ref: "#/$defs/vec2"
        description: >
          Y-axis range [low, high] in the figure's unit (deg, N m, mode); absent = automatic
          (Fig. 21: 0.5-24.5; not used by Fig. 18).
      show_reference:
        description: Draw the reference q^d as a thin grey line on position figures (A-FIG-1).
        type: boolean
        default: true
      show_events:
        description: Draw the event lines (disturbance, fault, phase changes; A-FIG-2).
        type: boolean
        default: true
      legend:
        description: Show the legend of the joints.
        type: boolean
        default: true
      title:
        description: Title above the axes; absent = no title.
        type: string
      width_in:
        $ref: "#/$defs/positive"
        description: Width of this figure, inches; absent = figures.style.width_in.
      height_in:
        $ref: "#/$defs/positive"
        description: Height of this figure, inches; absent = figures.style.height_in.

properties:
  model:
    description: The arm model (Section II, Appendix; A-MODEL-1..4).
    type: object
    additionalProperties: false
    default: {}
    properties:
      parameters:
        description: >
          CSV of the UArm II parameters of Table I (masses, inertias, lengths, friction),
          relative to the workflow root.
        type: string
        default: data/uarm2_parameters.csv
  plant:
    description: >
      The "true plant" of the simulations; the controllers always use the nominal Table I
      model (A-SIM-2, A-QLPV-12).
    type: object
    additionalProperties: false
    default: {}
    properties:
      kind:
        description: >
          nominal (Table I), scaled (masses, inertias and friction multiplied) or payload
          (a point mass at the tip of link 3) (A-SIM-2).
        enum: [nominal, scaled, payload]
        default: nominal
      mass_scale:
        $ref: "#/$defs/positive"
        description: Factor on the link masses of Table I; must be 1.0 when kind is nominal.
        default: 1.0
      inertia_scale:
        $ref: "#/$defs/positive"
        description: Factor on the link inertias of Table I; must be 1.0 when kind is nominal.
        default: 1.0
      friction_scale:
        $ref: "#/$defs/positive"
        description: Factor on the viscous friction of Table I; must be 1.0 when kind is nominal.
        default: 1.0
      payload_kg:
        description: Point mass at the tip of link 3, kg; used when kind is payload, must be 0 when nominal.
        type: number
        minimum: 0
        default: 0.0
  simulation:
    description: Sampled-data simulation of Sections VI (not stated in the paper; A-SIM-1).
    type: object
    additionalProperties: false
    default: {}
    properties:
      Ts:
        $ref: "#/$defs/positive"
        description: Controller sampling period (zero-order hold), s; 5 ms = 200 Hz (A-SIM-1).
        default: 0.005
      substeps:
        description: RK4 steps of the plant per sampling period; Ts / substeps must be <= 2 ms (A-SIM-1).
        type: integer
        minimum: 1
        default: 5
  brakes:
    description: >
      Pneumatic brakes: a spring-damper about the engagement position with a pressure lag
      (Section VI-C). The paper gives no brake data; the values are chosen to give its ~1 s
      oscillations (A-SIM-3).
    type: object
    additionalProperties: false
    default: {}
    properties:
      stiffness_Nm_per_rad:
        $ref: "#/$defs/positive"
        description: Brake stiffness k, N m/rad.
        default: 20.0
      damping_ratio:
        description: Damping ratio zeta of the brake, c_j = 2 zeta sqrt(k M_jj).
        type: number
        minimum: 0
        default: 0.2
      lag_s:
        $ref: "#/$defs/positive"
        description: Time constant of the engagement s(t) = 1 - exp(-(t - t_on) / lag_s), s.
        default: 0.02
  robustness:
    description: >
      The plant family and the sensor/actuator effects of the robustness study (issue 11;
      A-ROB-1..12). Used only by the batched simulator (replicate.simulation.batch); the paper-figure
      runs keep the plant of the plant section. Each item has its own switch.
    type: object
    additionalProperties: false
    default: {}
    properties:
      parametric:
        description: >
          Relative error per link of m, I, lc and F of Table I, drawn independently per
          plant and link (A-ROB-1). The controllers keep the nominal model.
        type: object
        additionalProperties: false
        default: {}
        properties:
          enabled:
            description: Draw the parametric errors (false - every plant has Table I's m, I, lc, F).
            type: boolean
            default: true
          m:
            $ref: "#/$defs/relative_error"
            description: Relative error of the link masses m_i.
            default: {distribution: uniform, spread: 0.1}
          I:
            $ref: "#/$defs/relative_error"
            description: Relative error of the link inertias I_i.
            default: {distribution: uniform, spread: 0.2}
          lc:
            $ref: "#/$defs/relative_error"
            description: Relative error of the centre-of-mass distances lc_i.
            default: {distribution: uniform, spread: 0.1}
          F:
            $ref: "#/$defs/relative_error"
            description: Relative error of the viscous friction coefficients F_i.
            default: {distribution: uniform, spread: 0.3}
      payload:
        description: A point mass at the tip of link 3, uniform in [low_kg, high_kg] per plant (A-ROB-2).
        type: object
        additionalProperties: false
        default: {}
        properties:
          enabled:
            description: Add the payload (false - no payload).
            type: boolean
            default: true
          low_kg:
            description: Lower end of the payload range, kg.
            type: number
            minimum: 0
            default: 0.0
          high_kg:
            description: Upper end of the payload range, kg.
            type: number
            minimum: 0
            default: 0.1
      coulomb:
        description: >
          Coulomb (dry) friction per joint, tau_c,j = Fc_j tanh(dq_j / v_s), with Fc_j
          uniform in [low_Nm_j, high_Nm_j] per plant (A-ROB-3).
        type: object
        additionalProperties: false
        default: {}
        properties:
          enabled:
            description: Add the Coulomb friction (false - viscous friction only, as Table I).
            type: boolean
            default: true
          low_Nm:
            $ref: "#/$defs/vec3"
            description: Lower end of Fc_j per joint, N m.
            default: [0.0, 0.0, 0.0]
          high_Nm:
            $ref: "#/$defs/vec3"
            description: Upper end of Fc_j per joint, N m.
            default: [0.02, 0.02, 0.02]
          smoothing_deg_s:
            $ref: "#/$defs/positive"
            description: Velocity scale v_s of the smooth sign tanh(dq / v_s), deg/s.
            default: 0.3
      actuator:
        description: >
          Actuator limits from the paper's V = alpha tau (alpha = 4.4 V/N m) and the
          Servo-To-Go analog output of +-10 V: |tau| <= voltage_limit_V / alpha_V_per_Nm
          = 2.27 N m (A-ROB-4).
        type: object
        additionalProperties: false
        default: {}
        properties:
          enabled:
            description: Saturate the torque (false - torques applied as computed; the limit still defines the saturated_s metric).
            type: boolean
            default: true
          alpha_V_per_Nm:
            $ref: "#/$defs/positive"
            description: Motor constant alpha of V = alpha tau, V/(N m) (Section VI).
            default: 4.4
          voltage_limit_V:
            $ref: "#/$defs/positive"
            description: Range of the analog output, +-V.
            default: 10.0
      dac:
        description: Quantization of the analog output over +-voltage_limit_V (A-ROB-5).
        type: object
        additionalProperties: false
        default: {}
        properties:
          enabled:
            description: Quantize the output voltage (false - continuous output).
            type: boolean
            default: true
          bits:
            description: Resolution of the D/A converter, bits (not stated in the paper).
            type: integer
            minimum: 1
            default: 13
      encoder:
        description: Quantization of the joint positions by the encoders (A-ROB-6).
        type: object
        additionalProperties: false
        default: {}
        properties:
          enabled:
            description: Quantize the measured positions (false - exact positions).
            type: boolean
            default: true
          counts_per_rev:
            description: >
              Encoder counts per joint revolution after quadrature decoding (not stated in
              the paper; plausible range 4000-100000).
            type: integer
            minimum: 1
            default: 4000
      velocity:
        description: >
          How the controllers get the joint velocities (A-ROB-7): exact (the true
          velocity), difference (backward difference of the measured positions over Ts) or
          filtered (that difference through a first-order low-pass filter).
        type: object
        additionalProperties: false
        default: {}
        properties:
          estimator:
            description: exact, difference or filtered.
            enum: [exact, difference, filtered]
            default: filtered
          cutoff_hz:
            $ref: "#/$defs/positive"
            description: Cut-off frequency of the filter, Hz (estimator filtered).
            default: 20.0
      noise:
        description: >
          Gaussian noise added to the measured positions before the quantization, one
          independent stream per plant (A-ROB-9).
        type: object
        additionalProperties: false
        default: {}
        properties:
          enabled:
            description: Add the noise (false - an encoder's only error is its quantization).
            type: boolean
            default: false
          std_counts:
            description: Standard deviation of the noise, in encoder counts.
            type: number
            minimum: 0
            default: 0.5
      delay:
        description: Computation delay between the measurement and the output (A-ROB-10).
        type: object
        additionalProperties: false
        default: {}
        properties:
          enabled:
            description: Delay the output (false - the torque acts at the sample it is computed from).
            type: boolean
            default: true
          samples:
            description: Delay in control samples (the torque of sample k acts from sample k + samples).
            type: integer
            minimum: 0
            default: 1
      divergence:
        description: >
          When a plant counts as diverged (A-ROB-11): its run stops there and is flagged with
          the time and the joint; the other plants go on.
        type: object
        additionalProperties: false
        default: {}
        properties:
          max_speed_deg_s:
            $ref: "#/$defs/positive"
            description: A joint faster than this, deg/s.
            default: 1000.0
          max_error_deg:
            $ref: "#/$defs/positive"
            description: A joint farther than this from its reference, deg.
            default: 180.0
          max_uncontrolled_error_deg:
            $ref: "#/$defs/positive"
            description: >
              An uncontrolled joint (neither in the phase's q_c nor locked: joint 1 in APA_u)
              farther than this from its reference, deg (A-LOCK-6).
            default: 90.0
      settling_band_deg:
        $ref: "#/$defs/positive"
        description: Band of the settling_time_s metric, deg (A-ROB-12; the pinned runs' 1 deg).
        default: 1.0
      study:
        description: >
          The Monte Carlo study (replicate.studies.robustness.study, A-ROB-14, -15): every run of Sections
          VI-VII on `plants` sampled plants, sharded into jobs of `shard_size` plants (Snakemake
          scatter/gather); the main study uses the items above as configured, each item study
          the same plants with only its items on.
        type: object
        additionalProperties: false
        default: {}
        properties:
          plants:
            description: Number of sampled plants (the default run's study is modest; 1e4-1e5 on a cluster, README).
            type: integer
            minimum: 1
            default: 64
          shard_size:
            description: Plants per shard job; the shard count is ceil(plants / shard_size). Results do not depend on it.
            type: integer
            minimum: 1
            default: 64
          item_plants:
            description: Each item study runs the first item_plants plants of the main study (a deterministic one, one plant).
            type: integer
            minimum: 1
            default: 16
          seed:
            description: Seed of the plant draws (replicate.arm.plant.sample_plants, A-ROB-8).
            type: integer
            minimum: 0
            default: 20040601
          band_plants:
            description: The first band_plants plants of the main study are kept for the band figure of the VI-C runs (0 - no band).
            type: integer
            minimum: 0
            default: 64
          item_studies:
            description: >
              Study name -> the items kept on (as configured above); every other item is
              switched off (velocity - the exact velocity). A study without a random item
              (parametric, payload, coulomb, noise) is deterministic and runs on one plant.
            type: object
            default:
              parametric: [parametric, payload]
              friction: [coulomb]
              sensors_actuators: [actuator, dac, encoder, velocity, noise, delay]
            additionalProperties:
              type: array
              minItems: 1
              uniqueItems: true
              items:
                enum: [parametric, payload, coulomb, actuator, dac, encoder, velocity, noise, delay]
      summary:
        description: How the report summarizes the study (A-ROB-16); changing it reruns only the report.
        type: object
        additionalProperties: false
        default: {}
        properties:
          confidence:
            description: Confidence level of the Wilson interval of the fraction of plants where a claim holds.
            type: number
            exclusiveMinimum: 0
            exclusiveMaximum: 1
            default: 0.95
          range_pct:
            description: Lower and upper percentiles of the range given beside each number's median.
            type: array
            minItems: 2
            maxItems: 2
            items: {description: "A percentile, 0-100.", type: number, minimum: 0, maximum: 100}
            default: [5.0, 95.0]
          unchanged_fraction:
            description: >
              A conclusion is "unchanged" by plant error when the lower Wilson bound of the
              fraction of plants that keep its nominal verdict is at least this.
            type: number
            exclusiveMinimum: 0.5
            maximum: 1
            default: 0.9
  seed:
    description: >
      Seed of every random check (the quasi-LPV certificate's random points; A-QLPV-11,
      A-REL-2).
    type: integer
    minimum: 0
    default: 20040601
  experiments:
    description: >
      The experiments of Sections VI and VII-C. Positions, durations and times are each
      experiment's data and required; run lengths are A-EXP-5.
    type: object
    additionalProperties: false
    required: [fully_actuated, underactuated, fault_no_brakes, fault_brakes, markov_fault]
    properties:
      fully_actuated:
        description: Section VI-A, Figs. 2-5 (configuration AAA).
        type: object
        additionalProperties: false
        required: [q0_deg, qf_deg, durations_s, t_end_s, disturbance]
        properties:
          q0_deg:
            $ref: "#/$defs/vec3"
            description: Initial joint positions, deg.
          qf_deg:
            $ref: "#/$defs/vec3"
            description: Set point of the joints, deg.
          durations_s:
            $ref: "#/$defs/vec3"
            description: Duration of each joint's quintic reference from q0 to qf, s.
          t_end_s:
            $ref: "#/$defs/positive"
            description: Length of the run, s (A-EXP-5).
          disturbance:
            $ref: "#/$defs/disturbance"
            description: The torque disturbance of Section VI-A (A-EXP-1).
      underactuated:
        description: >
          Section VI-B, Figs. 6-9 (configuration APA): phase APA_u (q_c = [q2, q3]) until joint
          2 settles, then APA_l (q_c = [q1, q3], joint 2 locked) (A-EXP-3).
        type: object
        additionalProperties: false
        required: [q0_deg, qf_deg, phase1_durations_s, phase2_durations_s, t_end_s, disturbance]
        properties:
          q0_deg:
            $ref: "#/$defs/vec3"
            description: Initial joint positions, deg.
          qf_deg:
            $ref: "#/$defs/vec3"
            description: Set point of the joints, deg.
          phase1_durations_s:
            $ref: "#/$defs/vec2"
            description: Durations of the quintic references of APA_u's joints [q2, q3], s.
          phase2_durations_s:
            $ref: "#/$defs/vec2"
            description: Durations of the quintic references of APA_l's joints [q1, q3], s.
          t_end_s:
            $ref: "#/$defs/positive"
            description: Length of the run, s (A-EXP-5).
          settle_tol_deg: &settle_tol_deg
            $ref: "#/$defs/positive"
            description: >
              The passive joint "has reached" its set point when |q2 - q2^f| <= this, deg
              (A-EXP-3).
            default: 1.0
          settle_tol_deg_s: &settle_tol_deg_s
            $ref: "#/$defs/positive"
            description: Velocity part of the same test, |dq2| <= this, deg/s (A-EXP-3).
            default: 5.0
          lock_rule: &lock_rule
            description: >
              When the passive joint is locked (issue 20): tolerance (|e| and |de| within the
              settle tolerances, A-EXP-3), timeout (as tolerance, or lock_margin_s after the
              reference has arrived, A-LOCK-2), velocity (|de| within settle_tol_deg_s alone,
              A-LOCK-3) or retry (as timeout; unlock and repeat while off target, at most
              lock_max_cycles locks, A-LOCK-4).
            enum: [tolerance, timeout, velocity, retry]
            default: tolerance
          lock_margin_s: &lock_margin_s
            $ref: "#/$defs/positive"
            description: >
              The timeout after the unlocked phase's reference has arrived (timeout, retry)
              and the time locked before retry checks the joint, s (A-LOCK-2, A-LOCK-4).
            default: 1.0
          lock_max_cycles: &lock_max_cycles
            type: integer
            minimum: 1
            description: The most locks of a retry run (A-LOCK-4).
            default: 3
          disturbance:
            $ref: "#/$defs/disturbance"
            description: The torque disturbance of Section VI-B, on joints 1 and 3 (A-EXP-2).
      fault_no_brakes:
        description: >
          Section VI-C, Figs. 10-13: AAA until joint 2 becomes free, then the APA phases take
          over the running reference without brakes (A-EXP-4).
        type: object
        additionalProperties: false
        required: [q0_deg, qf_deg, durations_s, fault_joint, fault_time_s,
                                   phase1_durations_s, phase2_durations_s, t_end_s]
        properties: &fault_properties
          q0_deg:
            $ref: "#/$defs/vec3"
            description: Initial joint positions, deg.
          qf_deg:
            $ref: "#/$defs/vec3"
            description: Set point of the joints, deg.
          durations_s:
            $ref: "#/$defs/vec3"
            description: Duration of each joint's quintic reference of the AAA phase, s.
          fault_joint:
            description: Joint whose actuator fails and becomes free (joint 2 in the paper).
            enum: [2]
          fault_time_s:
            $ref: "#/$defs/positive"
            description: Time of the fault, s.
          phase1_durations_s:
            $ref: "#/$defs/vec2"
            description: >
              Durations of APA_u's quintic references [q2, q3] after the fault, s (not given
              in VI-C: the VI-B values, A-EXP-4).
          phase2_durations_s:
            $ref: "#/$defs/vec2"
            description: Durations of APA_l's quintic references [q1, q3], s (A-EXP-4).
          t_end_s:
            $ref: "#/$defs/positive"
            description: Length of the run, s (A-EXP-5).
          settle_tol_deg: *settle_tol_deg
          settle_tol_deg_s: *settle_tol_deg_s
          lock_rule: *lock_rule
          lock_margin_s: *lock_margin_s
          lock_max_cycles: *lock_max_cycles
      fault_brakes:
        description: >
          Section VI-C, Figs. 14-17: as fault_no_brakes, but all joints are locked for
          brake_time_s after the fault, then APA_u restarts from rest (A-EXP-4, A-SIM-3).
        type: object
        additionalProperties: false
        required: [q0_deg, qf_deg, durations_s, fault_joint, fault_time_s, brake_time_s,
                   phase1_durations_s, phase2_durations_s, t_end_s]
        properties:
          <<: *fault_properties
          brake_time_s:
            $ref: "#/$defs/positive"
            description: t_f, time all joints stay braked between the fault and the APA phases, s (VI-C).
      markov_fault:
        description: >
          Section VII-C, Figs. 19-21: the Markovian controller keeps the original reference
          through the fault (A-EXP-4).
        type: object
        additionalProperties: false
        required: [q0_deg, qf_deg, durations_s, fault_joint, fault_time_s, t_end_s, Ts]
        properties:
          q0_deg:
            $ref: "#/$defs/vec3"
            description: Initial joint positions, deg.
          qf_deg:
            $ref: "#/$defs/vec3"
            description: Set point of the joints, deg.
          durations_s:
            $ref: "#/$defs/vec3"
            description: Duration of each joint's quintic reference, s.
          fault_joint:
            description: Joint whose actuator fails and becomes free (joint 2 in the paper).
            enum: [2]
          fault_time_s:
            $ref: "#/$defs/positive"
            description: Time of the fault, s.
          t_end_s:
            $ref: "#/$defs/positive"
            description: Length of the run, s (A-EXP-5).
          Ts:
            $ref: "#/$defs/positive"
            description: >
              Controller sampling period of this run, s; must equal markov.Ts (A-MJ-2, A-SIM-1).
          settle_tol_deg: *settle_tol_deg
          settle_tol_deg_s: *settle_tol_deg_s
          lock_rule: *lock_rule
          lock_margin_s: *lock_margin_s
          lock_max_cycles: *lock_max_cycles
  game_theory:
    description: >
      Nonlinear H-infinity designs by game theory (Section V), one per phase (A-GT-1,
      A-GT-2).
    type: object
    additionalProperties: false
    required: [AAA, APA_u, APA_l]
    properties:
      AAA:
        $ref: "#/$defs/gt_phase"
        description: Fully actuated design (Section VI-A).
      APA_u:
        $ref: "#/$defs/gt_phase"
        description: Underactuated phase 1, q_c = [q2, q3] (Section VI-B).
      APA_l:
        $ref: "#/$defs/gt_phase"
        description: Underactuated phase 2, q_c = [q1, q3] with joint 2 locked (Section VI-B).
  quasi_lpv:
    description: >
      Quasi-LPV H-infinity state-feedback designs (Section IV; VI-A, VI-B), one per phase;
      docs/assumptions.md (A-QLPV) and docs/quasi_lpv_gamma.md.
    type: object
    additionalProperties: false
    required: [AAA, APA_u, APA_l]
    properties:
      solver:
        description: >
          LMI solver route of every phase (A-QLPV-10, A-QLPV-13): SCHUR_IPM (the project's
          interior-point method on the structured Schur complement), CLARABEL or SCS through
          cvxpy, CLARABEL_DIRECT (Clarabel on the conic problem assembled with
          scipy.sparse, without cvxpy), or CVXOPT (CVXOPT's conelp, the same method as
          SCHUR_IPM, on the equilibrated dense problem, with SCHUR_IPM's solver_options;
          compared in docs/quasi_lpv_gamma.md).
        enum: [SCHUR_IPM, CLARABEL, CLARABEL_DIRECT, SCS, CVXOPT, CVXOPT_DENSE]
        default: SCHUR_IPM
      reading:
        description: >
          The reading (a name of quasi_lpv.readings) whose designs are the workflow's
          quasi-LPV gains, results/gains/quasi_lpv/<phase>.parquet, used by every paper-figure
          run; chosen by the rule of A-QLPV-16 (A-QLPV-18).
        type: string
        default: position_degrees
      readings:
        description: >
          Named readings of the quasi-LPV design (issue 23, A-QLPV-17): each a description and
          the settings it overrides in every phase (performance, k_max; absent keys keep the
          phase's value). A non-default reading's designs are
          results/quasi_lpv_readings/<reading>/gains/<phase>.parquet, its runs
          results/quasi_lpv_readings/<reading>/<experiment>.parquet; every reading has a
          friction run and a row of results/tables/quasi_lpv_readings.csv (target
          quasi_lpv_readings).
        type: object
        propertyNames: {pattern: "^[a-z][a-z0-9_]*$"}
        minProperties: 1
        default:
          position_degrees: {description: "only the position error in degrees in z (w = 180/pi), k_max by the at-rest rule (r = 0.1)", performance: {position_unit: deg}, k_max: 828.1}
        additionalProperties:
          description: One reading; unknown keys are rejected by replicate.config.check_config.
          type: object
          required: [description]
          properties:
            description: {type: string, description: What the reading assumes.}
            k_max:
              type: number
              exclusiveMinimum: 0
              description: >
                Bound of X(rho) >= I / k_max in every phase (no default: absent, the phase's
                k_max); the weighted readings' follow the at-rest rule of A-QLPV-17.
            performance:
              description: >
                Units and weights of the errors in z1 = C1 x = [v dq~; w q~] (eq. (11)):
                v = velocity_weight x (180/pi if velocity_unit is deg), w likewise.
              type: object
              additionalProperties: false
              properties:
                velocity_unit: {enum: [rad, deg], default: rad, description: "Unit of the velocity error in z1 (rad/s or deg/s)."}
                position_unit: {enum: [rad, deg], default: rad, description: "Unit of the position error in z1 (rad or deg)."}
                velocity_weight: {type: number, exclusiveMinimum: 0, default: 1.0, description: "Weight on the velocity error in z1."}
                position_weight: {type: number, exclusiveMinimum: 0, default: 1.0, description: "Weight on the position error in z1."}
      AAA:
        $ref: "#/$defs/lpv_phase"
        description: Fully actuated design, rho = [q~2, q~3] (Section VI-A).
      APA_u:
        $ref: "#/$defs/lpv_phase"
        description: Underactuated phase 1, q_c = [q2, q3], rho = [q~2, q~3] (Section VI-B).
      APA_l:
        $ref: "#/$defs/lpv_phase"
        description: >
          Underactuated phase 2, q_c = [q1, q3] with joint 2 locked, rho = [q~3, dq~3]
          (Section VI-B).
  markov:
    description: >
      Markov-jump H-infinity design with 24 modes (Section VII; A-MJ-1..10).
    type: object
    additionalProperties: false
    required: [pd_gains]
    properties:
      Ts:
        $ref: "#/$defs/positive"
        description: >
          Sampling period of the discrete-time design (zero-order hold), s; not given in the
          paper, inferred from the authors' toolbox (A-MJ-2).
        default: 0.02
      transition:
        description: >
          CSV of the 24 x 24 transition matrix P of eq. (37), relative to the workflow root;
          the authors' toolbox values (A-MJ-6).
        type: string
        default: data/markov_transition.csv
      points_deg:
        $ref: "#/$defs/vec2"
        description: >
          Joint positions of the linearization points, one per area of each joint, deg
          (Table III: 5 and 15 deg; zero velocity, A-MJ-4).
        default: [5.0, 15.0]
      area_boundary_deg:
        description: >
          Boundary between the two areas of each joint's workspace, deg: joint j is in area 2
          iff q_j >= boundary (Section VII-C, "steps of 10 deg"; A-MJ-7).
        type: number
        default: 10.0
      gamma_bisection_tol:
        description: Relative tolerance of the gamma bisection, stop when hi - lo <= tol hi (A-MJ-5).
        type: number
        exclusiveMinimum: 0
        exclusiveMaximum: 1
        default: 0.01
      gamma_max:
        $ref: "#/$defs/positive"
        description: Upper end of the gamma bisection; must be feasible (A-MJ-5).
        default: 1000.0
      riccati_tol:
        $ref: "#/$defs/positive"
        description: >
          Stop of the coupled-Riccati value iteration, max|dX| <= tol max(1, max|X|)
          (A-MJ-9).
        default: 1.0e-10
      riccati_max_iter:
        description: Iteration cap of the coupled-Riccati value iteration (A-MJ-9).
        type: integer
        minimum: 1
        default: 20000
      pd_discretization:
        description: >
          sampled: A_i = Ad - Bd K, the PD applied at the samples; continuous: ZOH of
          A - B K, the printed order (A-MJ-2).
        enum: [sampled, continuous]
        default: sampled
      performance_output:
        description: >
          torque: z = [e; tau], the paper's C~, D~; input: z = [e; u], one toolbox file
          (A-MJ-10, A-MJ-1).
        enum: [torque, input]
        default: torque
      padding:
        description: >
          Embedding of the 4-state APA modes in the 6-state model: hold puts 1 on the A
          diagonal of the joints outside q_c (toolbox data), zero puts 0 there (A-MJ-3).
        enum: [hold, zero]
        default: hold
      sign:
        description: >
          consistent: e = q - q^d with tau = u - K_P e - K_D de, the reading under which the
          printed PD gains stabilize; printed: the printed +M^-1 K_P of A~ taken literally,
          i.e. the design model is A + B [K_P K_D] and the controller applies
          tau = u + [K_P K_D] e (A-MJ-1).
        enum: [consistent, printed]
        default: consistent
      disturbance_scale:
        $ref: "#/$defs/positive"
        description: >
          Scale s of the disturbance input, W = s B (eq. (36) has W = B; A-MJ-5). gamma_min
          is proportional to s with the same controller.
        default: 1.0
      design_parameters:
        description: >
          CSV of the arm parameters of the design model, relative to the workflow root
          (Table I by default; the toolbox reading uses data/uarm2_parameters_toolbox.csv,
          A-MJ-11). The simulated plant is always model.parameters.
        type: string
        default: data/uarm2_parameters.csv
      reading:
        description: >
          The reading (a name of markov.readings) whose gains are the default Markov gains,
          results/gains/markov/uarm2.parquet, used by the VII-C run and Figs. 18-21 (A-MJ-12).
        type: string
        default: paper
      readings:
        description: >
          Named readings of the Markov design, each a set of overrides of the settings above
          (absent keys: the base value). The default reading (markov.reading) is stored at
          results/gains/markov/uarm2.parquet, every other one at
          results/gains/markov/uarm2_<reading>.parquet, with its VII-C run under
          results/markov_readings/<reading>/ and one row in results/tables/markov_readings.csv
          (A-MJ-12).
        type: object
        propertyNames: {pattern: "^[a-z][a-z0-9_]*$"}
        minProperties: 1
        additionalProperties:
          description: >
            One reading: a description and the settings it overrides (no defaults here: an
            absent key keeps the base value of markov).
          type: object
          additionalProperties: false
          required: [description]
          properties:
            description:
              description: What the reading is, in one sentence (shown in the readings table).
              type: string
            sign:
              description: As markov.sign.
              enum: [consistent, printed]
            pd_discretization:
              description: As markov.pd_discretization.
              enum: [sampled, continuous]
            performance_output:
              description: As markov.performance_output.
              enum: [torque, input]
            padding:
              description: As markov.padding.
              enum: [hold, zero]
            disturbance_scale:
              $ref: "#/$defs/positive"
              description: As markov.disturbance_scale.
            design_parameters:
              description: As markov.design_parameters.
              type: string
            pd_gains:
              description: As markov.pd_gains (all three phases).
              type: object
              additionalProperties: false
              required: [AAA, APA_u, APA_l]
              properties:
                AAA: {$ref: "#/$defs/pd_pair", description: As markov.pd_gains.AAA.}
                APA_u: {$ref: "#/$defs/pd_pair", description: As markov.pd_gains.APA_u.}
                APA_l: {$ref: "#/$defs/pd_pair", description: As markov.pd_gains.APA_l.}
        default:
          paper:
            description: The paper's conventions as read by this project (A-MJ-1..10).
      gamma_account:
        description: >
          Settings of the account of the paper's gamma = 10 in the readings table (A-MJ-5):
          the W scale factor 10 / gamma_min of each reading is compared with the constants
          of the setup.
        type: object
        additionalProperties: false
        default: {}
        properties:
          motor_constant_V_per_Nm:
            $ref: "#/$defs/positive"
            description: >
              The motor model V = alpha tau of Section VI, alpha = 4.4 V/N m: a candidate
              scale of the disturbance (w in volts).
            default: 4.4
          match_rtol:
            $ref: "#/$defs/positive"
            description: >
              A constant explains a reading's scale factor when it lies within this relative
              distance of it.
            default: 0.05
      pd_gains:
        description: Preliminary PD gains of each configuration, phase-specific, no defaults (Section VII-C; A-MJ-1).
        type: object
        additionalProperties: false
        required: [AAA, APA_u, APA_l]
        properties:
          AAA:
            $ref: "#/$defs/pd_pair"
            description: PD gains of the fully actuated modes 1-8 (3 x 3).
          APA_u:
            $ref: "#/$defs/pd_pair"
            description: PD gains of the APA_u modes 9-16, q_c = [q2, q3] (2 x 2).
          APA_l:
            $ref: "#/$defs/pd_pair"
            description: PD gains of the APA_l modes 17-24, q_c = [q1, q3] (2 x 2).
  figures:
    description: >
      Figures 2-21 (A-FIG-1..3); Fig. 1 is a photograph and not reproduced.
    type: object
    additionalProperties: false
    default: {}
    properties:
      style:
        description: Style shared by every figure; changing it reruns every figure (A-FIG-1, A-REL-4).
        type: object
        additionalProperties: false
        default: {}
        properties:
          width_in:
            $ref: "#/$defs/positive"
            description: Width of a figure, inches (one journal column).
            default: 3.5
          height_in:
            $ref: "#/$defs/positive"
            description: Height of a figure, inches.
            default: 2.6
          dpi:
            description: Resolution of the PNG files, dots per inch.
            type: integer
            minimum: 20
            default: 150
          font_size:
            $ref: "#/$defs/positive"
            description: Font size, pt.
            default: 7.0
          line_width:
            $ref: "#/$defs/positive"
            description: Line width of the joint curves, pt.
            default: 1.0
      fig02: {$ref: "#/$defs/figure_options", default: {}, description: "Options of Fig. 2."}
      fig03: {$ref: "#/$defs/figure_options", default: {}, description: "Options of Fig. 3."}
      fig04: {$ref: "#/$defs/figure_options", default: {}, description: "Options of Fig. 4."}
      fig05: {$ref: "#/$defs/figure_options", default: {}, description: "Options of Fig. 5."}
      fig06: {$ref: "#/$defs/figure_options", default: {}, description: "Options of Fig. 6."}
      fig07: {$ref: "#/$defs/figure_options", default: {}, description: "Options of Fig. 7."}
      fig08: {$ref: "#/$defs/figure_options", default: {}, description: "Options of Fig. 8."}
      fig09: {$ref: "#/$defs/figure_options", default: {}, description: "Options of Fig. 9."}
      fig10: {$ref: "#/$defs/figure_options", default: {}, description: "Options of Fig. 10."}
      fig11: {$ref: "#/$defs/figure_options", default: {}, description: "Options of Fig. 11."}
      fig12: {$ref: "#/$defs/figure_options", default: {}, description: "Options of Fig. 12."}
      fig13: {$ref: "#/$defs/figure_options", default: {}, description: "Options of Fig. 13."}
      fig14: {$ref: "#/$defs/figure_options", default: {}, description: "Options of Fig. 14."}
      fig15: {$ref: "#/$defs/figure_options", default: {}, description: "Options of Fig. 15."}
      fig16: {$ref: "#/$defs/figure_options", default: {}, description: "Options of Fig. 16."}
      fig17: {$ref: "#/$defs/figure_options", default: {}, description: "Options of Fig. 17."}
      fig19: {$ref: "#/$defs/figure_options", default: {}, description: "Options of Fig. 19."}
      fig20: {$ref: "#/$defs/figure_options", default: {}, description: "Options of Fig. 20."}
      fig21: {$ref: "#/$defs/figure_options", default: {}, description: "Options of Fig. 21."}
      fig18:
        description: >
          Options of Fig. 18, the Markov model drawn from the transition matrix (A-FIG-3):
          the generic figure options, with a two-column default size.
        type: object
        additionalProperties: false
        default: {}
        properties:
          <<: *figure_option_properties
          width_in:
            $ref: "#/$defs/positive"
            description: Width of Fig. 18, inches (two journal columns).
            default: 7.0
          height_in:
            $ref: "#/$defs/positive"
            description: Height of Fig. 18, inches.
            default: 4.6
  sensitivity:
    description: >
      The one-at-a-time sensitivity study of the unstated choices (issue 14; `snakemake
      --cores 2 sensitivity`, not part of the default run).
    type: object
    additionalProperties: false
    default: {}
    properties:
      registry:
        description: >
          The registry of the choices that can vary, their alternatives and the reasons for
          the ranges (docs/choices.yaml, beside the assumptions register), relative to the
          workflow root.
        type: string
        default: docs/choices.yaml
      choices:
        description: >
          Which choices of the registry to vary: "all", or a list of their ids.
        oneOf:
          - {const: all}
          - {type: array, items: {type: string}, minItems: 1}
        default: all
  verdicts:
    description: >
      The verdicts study (issue 21; `snakemake --cores 2 verdicts`, not part of the default
      run; A-VER-1..6): every claim and reproduced number judged on the first `plants`
      plants of the robustness family under every combination of the quasi-LPV readings,
      the lock rules and the Markov readings listed here (the full factorial), and the
      default combination under each sensitivity variant of sensitivity_variants (a
      fractional axis, one factor at a time).
    type: object
    additionalProperties: false
    default: {}
    properties:
      plants:
        description: >
          Plants per combination: the first plants of the robustness family (its seed,
          robustness.study.seed), an integer >= 1 (checked by check_config).
        type: integer
        default: 32
      shard_size:
        description: >
          Plants per evaluation job (verdicts_evaluate: one job per quasi-LPV reading and
          shard, each reading only its plants' rows of the run sets), an integer >= 1
          (checked by check_config).
        type: integer
        default: 32
      quasi_lpv_readings:
        description: >
          The quasi-LPV readings of the grid (names of quasi_lpv.readings); null: every
          reading. A non-empty list of known names (checked by check_config).
        type: [array, "null"]
        items: {type: string, description: "A reading of quasi_lpv.readings."}
        default: null
      lock_rules:
        description: >
          The passive-joint lock rules of the grid (tolerance, timeout, velocity, retry),
          each set on every experiment with a lock_rule; null: every rule. A non-empty list
          of known rules (checked by check_config).
        type: [array, "null"]
        items: {type: string, description: "A lock rule of experiments.*.lock_rule."}
        default: null
      markov_readings:
        description: >
          The Markov readings of the grid (names of markov.readings); null: every reading.
          A non-empty list of known names (checked by check_config).
        type: [array, "null"]
        items: {type: string, description: "A reading of markov.readings."}
        default: null
      sensitivity_variants:
        description: >
          The fractional axis (A-VER-2): sensitivity variants (names <choice>__<label> of
          docs/choices.yaml, among sensitivity.choices), each one extra combination, the
          default combination with that variant's overrides (one factor at a time, not
          crossed with the other axes; its designs are the sensitivity study's own). `auto`:
          every variant that flips a claim on the nominal plant in
          results/sensitivity/table.parquet when that table exists at DAG-build time (none
          otherwise); `[]`: no variant; a list: those variants (each known and once, checked
          by check_config).
        oneOf:
          - {type: string, enum: [auto], description: "From the sensitivity table when present."}
          - type: array
            description: "Variant names of the sensitivity study."
            items: {type: string, description: "A variant <choice>__<label>."}
        default: auto
  l2gain:
    description: >
      The L2-gain check of every design on the simulated arm and of the Markov design on its
      MJLS (issue 12; results/tables/l2_gain.csv, A-L2-1..8). The estimator's budget: the
      horizon, the levels and the iterations set its cost (benchmarks/l2gain.py).
    type: object
    additionalProperties: false
    default: {}
    properties:
      estimator:
        description: The search for the worst disturbance, shared by every design (A-L2-6).
        type: object
        additionalProperties: false
        default: {}
        properties:
          iterations:
            description: >
              Power-iteration steps (adjoint run + forward run) at the largest disturbance
              level, from the small-signal direction (the smaller levels run that direction
              only); 0 = only that direction and the floors.
            type: integer
            minimum: 0
            default: 1
          linear_iterations:
            description: >
              Forward/adjoint products of the Lanczos-accelerated power iteration on the
              linearization along the undisturbed run (the small-signal direction).
            type: integer
            minimum: 1
            default: 30
          rtol:
            description: A power iteration stops when its ratio changes by less than this (relative).
            type: number
            exclusiveMinimum: 0
            default: 1.0e-6
          chirp_band_hz:
            $ref: "#/$defs/vec2"
            description: Frequency band [low, high] of the chirp floor, Hz (logarithmic sweep).
            default: [0.05, 20.0]
      arm:
        description: The designs on the simulated arm (the project's simulator, A-L2-4, A-L2-6).
        type: object
        additionalProperties: false
        default: {}
        properties:
          horizon_s:
            $ref: "#/$defs/positive"
            description: >
              Duration of the disturbance of a game-theory or quasi-LPV check, s, from the
              start of its scenario (rounded to whole samples of simulation.Ts).
            default: 2.0
          tail_s:
            description: Time the output is recorded after the disturbance ends, s (>= 0).
            type: number
            minimum: 0
            default: 0.5
          markov_horizon_s:
            $ref: "#/$defs/positive"
            description: >
              Duration of the disturbance of the Markovian check on the arm (the VII-C run,
              fault at experiments.markov_fault.fault_time_s), s (rounded to whole samples
              of markov.Ts).
            default: 4.5
          markov_tail_s:
            description: Time the Markovian check records the output after the disturbance, s.
            type: number
            minimum: 0
            default: 0.5
          amplitudes_Nm:
            description: >
              Disturbance levels, as the RMS joint torque (N m) over the horizon of the
              small-signal worst direction along the undisturbed run: increasing, > 0. The
              paper's VI-A disturbance peaks at about 0.05 N m (A-EXP-1).
            type: array
            items: {type: number, exclusiveMinimum: 0, description: One RMS torque level, N m.}
            minItems: 1
            default: [0.003, 0.03, 0.3]
          jacobian_step_s:
            $ref: "#/$defs/positive"
            description: >
              Jacobians of the one-period map are taken every jacobian_step_s (rounded to
              samples) and interpolated in between, s.
            default: 0.1
          jacobian_dense_s:
            description: Jacobians at every sample for this long after a phase starts (brakes engage), s.
            type: number
            minimum: 0
            default: 0.1
          fd_step:
            $ref: "#/$defs/positive"
            description: Relative step of the finite differences of the one-period map.
            default: 1.0e-6
          diagnose:
            description: >
              The computations that explain a violated certificate (A-L2-8): the sampling
              and, for a phase with a locked joint, the brake.
            type: object
            additionalProperties: false
            default: {}
            properties:
              refine:
                description: The small-signal estimate again with the controller sampled this many times faster.
                type: integer
                minimum: 2
                default: 5
              brake_stiffness_factor:
                $ref: "#/$defs/positive"
                description: The small-signal estimate again with the brake stiffness times this.
                default: 100.0
              brake_lag_factor:
                $ref: "#/$defs/positive"
                description: The same estimate with the brake's pressure lag times this (with the stiffness factor).
                default: 0.025
      mjls:
        description: The Markov design on its 24-mode MJLS (A-L2-7).
        type: object
        additionalProperties: false
        default: {}
        properties:
          horizon_steps:
            description: Samples (of markov.Ts) the deterministic disturbance acts on.
            type: integer
            minimum: 1
            default: 250
          tail_steps:
            description: Samples the output is recorded after the disturbance ends.
            type: integer
            minimum: 0
            default: 50
          initial_mode:
            description: Initial mode of the chain (1..24; the paper starts at operation point 1, VII-C).
            type: integer
            minimum: 1
            default: 1
  compare:
    description: Comparison with the paper's numbers and claims (results/comparison.md; A-CMP-1..13).
    type: object
    additionalProperties: false
    default: {}
    properties:
      reference_dir:
        description: >
          Folder of the reference tables transcribed from the paper (data/reference/*.csv),
          relative to the workflow root (A-CMP-12).
        type: string
        default: data/reference
      rel_tol:
        description: >
          A reproduced number matches the paper's if |reproduced - paper| / |paper| <= rel_tol
          (A-CMP-11).
        type: number
        exclusiveMinimum: 0
        exclusiveMaximum: 1
        default: 0.10
      energy_method:
        description: >
          Integration rule of the energy of Table IV and of the energy claim (A-CMP-1):
          left = left Riemann sum over the control samples (exact for the zero-order-hold
          torque), trapezoid = trapezoidal rule.
        enum: [left, trapezoid]
        default: left
      claim_params:
        description: >
          Overrides of the parameters of claims (data/reference/claims.csv column params),
          by claim id, e.g. {C-VIA-1: {band_deg: 1.0}} or {C-VIC-1: {verdict: {value: 4.0}}};
          nested mappings are merged into the claim's params. Empty: the claims as
          transcribed (A-CMP-3..10; the sensitivity study varies them).
        type: object
        default: {}
        additionalProperties:
          description: The parameter overrides of one claim (by parameter name).
          type: object
  general_faults:
    description: >
      The general-fault study (issue 15; snakemake --cores 2 general_faults, outside the
      default run; A-GF-1..6): a free-joint fault in any joint, the 56-mode Markov model and
      the phase-wise designs of the faults of joints 1 and 3 (PAA_u, PAA_l, AAP_u, AAP_l; the
      joint-2 phases are the paper's, configured above).
    type: object
    additionalProperties: false
    default: {}
    properties:
      markov:
        description: The 56-mode Markov-jump design; its other settings are the default reading's (markov).
        type: object
        additionalProperties: false
        default: {}
        properties:
          transition:
            description: >
              CSV of the 56 x 56 transition matrix, eq. (37) generalised (A-GF-2), relative
              to the workflow root.
            type: string
            default: data/markov_transition_general.csv
          pd_gains:
            description: >
              Preliminary PD gains of the new phases (2 x 2; rows: active joints, columns:
              q_c). Zero by default (A-GF-3): with z = [e; tau] the PD is a change of the
              input variable and gamma_min does not depend on it.
            type: object
            additionalProperties: false
            default:
              PAA_u: {KP: [[0.0, 0.0], [0.0, 0.0]], KD: [[0.0, 0.0], [0.0, 0.0]]}
              PAA_l: {KP: [[0.0, 0.0], [0.0, 0.0]], KD: [[0.0, 0.0], [0.0, 0.0]]}
              AAP_u: {KP: [[0.0, 0.0], [0.0, 0.0]], KD: [[0.0, 0.0], [0.0, 0.0]]}
              AAP_l: {KP: [[0.0, 0.0], [0.0, 0.0]], KD: [[0.0, 0.0], [0.0, 0.0]]}
            required: [PAA_u, PAA_l, AAP_u, AAP_l]
            properties:
              PAA_u: {$ref: "#/$defs/pd_pair", description: "Fault of joint 1, joint 1 free, q_c = [q1, q3]."}
              PAA_l: {$ref: "#/$defs/pd_pair", description: "Fault of joint 1, joint 1 locked, q_c = [q2, q3]."}
              AAP_u: {$ref: "#/$defs/pd_pair", description: "Fault of joint 3, joint 3 free, q_c = [q2, q3]."}
              AAP_l: {$ref: "#/$defs/pd_pair", description: "Fault of joint 3, joint 3 locked, q_c = [q1, q2]."}
          lmi_lumped:
            description: >
              Solve the independent LMI check on the exact lumped reduction by the q1
              symmetry (28 instead of 56 modes; 27 s instead of 76 s, A-GF-4).
            type: boolean
            default: true
      divergence:
        description: >
          A run of the study diverges when an error exceeds max_error_deg or a speed
          max_speed_deg_s; its torque is switched off from then on and the run is recorded
          as unstable (A-GF-6; the bounds of robustness.divergence, A-ROB-11).
        type: object
        additionalProperties: false
        default: {}
        properties:
          max_error_deg:
            $ref: "#/$defs/positive"
            description: Bound on every joint's tracking error, deg.
            default: 180.0
          max_speed_deg_s:
            $ref: "#/$defs/positive"
            description: Bound on every joint's speed, deg/s.
            default: 1000.0
      game_theory:
        description: >
          Game-theory weights of the new phases (A-GF-5): the paper's underactuated weights
          (APA_u, APA_l) reused.
        type: object
        additionalProperties: false
        default:
          PAA_u: {Q1: 1.0, Q2: 4.0, Q12: 0.0, R: 3.5, gamma: 1.9}
          PAA_l: {Q1: 1.0, Q2: 4.0, Q12: 0.0, R: 3.5, gamma: 1.9}
          AAP_u: {Q1: 1.0, Q2: 4.0, Q12: 0.0, R: 3.5, gamma: 1.9}
          AAP_l: {Q1: 1.0, Q2: 4.0, Q12: 0.0, R: 3.5, gamma: 1.9}
        required: [PAA_u, PAA_l, AAP_u, AAP_l]
        properties:
          PAA_u: {$ref: "#/$defs/gt_phase", description: "Fault of joint 1, joint 1 free, q_c = [q1, q3]."}
          PAA_l: {$ref: "#/$defs/gt_phase", description: "Fault of joint 1, joint 1 locked, q_c = [q2, q3]."}
          AAP_u: {$ref: "#/$defs/gt_phase", description: "Fault of joint 3, joint 3 free, q_c = [q2, q3]."}
          AAP_l: {$ref: "#/$defs/gt_phase", description: "Fault of joint 3, joint 3 locked, q_c = [q1, q2]."}
      quasi_lpv:
        description: >
          Quasi-LPV designs of the new phases (A-GF-7), chosen by the rules of the paper's
          APA phases (Section VI-B): rho = the position errors of the controlled joints that
          M(q) depends on (M does not depend on q1), and when only one remains, that joint's
          position and velocity errors (as APA_l); boxes, rates and bases are the paper's for
          the same kind of rho; the other keys (velocity vertices 60 deg/s, k_max, the
          certificate, ...) take the defaults of lpv_phase, as the paper's phases. The solver
          and the seed are quasi_lpv.solver and seed.
        type: object
        additionalProperties: false
        default:
          PAA_u: {scheduling: [q3_err, dq3_err], box_deg: [[-30.0, 30.0], [-50.0, 50.0]], rate_deg_s: [50.0, 30.0], basis: [one, cos_rho1, cos_rho1], n_basis: [one, cos_rho1, cos_rho1], L: 5, xn_iterations: 2}
          PAA_l: {scheduling: [q2_err, q3_err], box_deg: [[-30.0, 30.0], [-30.0, 30.0]], rate_deg_s: [50.0, 50.0], basis: [one, cos_rho1, cos_rho2], n_basis: [one, cos_rho1, cos_rho2], L: 5, xn_iterations: 2}
          AAP_u: {scheduling: [q2_err, q3_err], box_deg: [[-30.0, 30.0], [-30.0, 30.0]], rate_deg_s: [50.0, 50.0], basis: [one, cos_rho1, cos_rho2], n_basis: [one, cos_rho1, cos_rho2], L: 5, xn_iterations: 2}
          AAP_l: {scheduling: [q2_err, dq2_err], box_deg: [[-30.0, 30.0], [-50.0, 50.0]], rate_deg_s: [50.0, 30.0], basis: [one, cos_rho1, cos_rho1], n_basis: [one, cos_rho1, cos_rho1], L: 5, xn_iterations: 2}
        required: [PAA_u, PAA_l, AAP_u, AAP_l]
        properties:
          PAA_u: {$ref: "#/$defs/lpv_phase", description: "Fault of joint 1, joint 1 free, q_c = [q1, q3]: rho = [q~3, dq~3] (M depends on q2, q3; q2 is not in q_c), as APA_l."}
          PAA_l: {$ref: "#/$defs/lpv_phase", description: "Fault of joint 1, joint 1 locked, q_c = [q2, q3]: rho = [q~2, q~3], as APA_u."}
          AAP_u: {$ref: "#/$defs/lpv_phase", description: "Fault of joint 3, joint 3 free, q_c = [q2, q3]: rho = [q~2, q~3], as APA_u."}
          AAP_l: {$ref: "#/$defs/lpv_phase", description: "Fault of joint 3, joint 3 locked, q_c = [q1, q2]: rho = [q~2, dq~2] (q3 is locked), as APA_l."}
