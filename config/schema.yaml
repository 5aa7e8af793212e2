$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  Configuration of the replication of Siqueira & Terra (2004). Structural rules live here;
  semantic rules (a stochastic transition matrix, an inverted box, R < gamma^2 I, ...) are
  checked by replicate.config.check_config before any rule runs.
type: object
additionalProperties: false
required: [model, plant, simulation, brakes, seed, experiments, game_theory, quasi_lpv,
           markov, figures, compare]

$defs:
  vec3:
    type: array
    items: {type: number}
    minItems: 3
    maxItems: 3
  vec2:
    type: array
    items: {type: number}
    minItems: 2
    maxItems: 2
  positive: {type: number, exclusiveMinimum: 0}
  disturbance:
    type: object
    additionalProperties: false
    required: [start_s, amplitude_Nm, decay_per_s, omega_rad_s, time_base]
    properties:
      start_s: {type: number, minimum: 0}
      amplitude_Nm: {$ref: "#/$defs/vec3"}
      decay_per_s: {$ref: "#/$defs/vec3"}
      omega_rad_s: {$ref: "#/$defs/positive"}
      time_base: {enum: [absolute, shifted]}
  gt_phase:
    type: object
    additionalProperties: false
    required: [Q1, Q2, Q12, R, gamma]
    properties:
      Q1: {$ref: "#/$defs/positive"}
      Q2: {$ref: "#/$defs/positive"}
      Q12: {type: number}
      R: {$ref: "#/$defs/positive"}
      gamma: {$ref: "#/$defs/positive"}
  lpv_phase:
    type: object
    additionalProperties: false
    required: [scheduling, box_deg, rate_deg_s, basis, L, xn_iterations]
    properties:
      scheduling:
        type: array
        items: {enum: [q1_err, q2_err, q3_err, dq1_err, dq2_err, dq3_err]}
        minItems: 1
      box_deg:
        type: array
        items: {$ref: "#/$defs/vec2"}
        minItems: 1
      rate_deg_s:
        type: array
        items: {$ref: "#/$defs/positive"}
        minItems: 1
      basis: {$ref: "#/$defs/lpv_basis"}
      n_basis: {$ref: "#/$defs/lpv_basis"}
      L: {type: integer, minimum: 2}
      xn_iterations: {type: integer, minimum: 0}
      velocity:
        type: object
        additionalProperties: false
        properties:
          mode: {enum: [zero, vertices]}
          bound_deg_s: {$ref: "#/$defs/vec3"}
      design_q_deg: {$ref: "#/$defs/vec3"}
      k_max:
        oneOf:
          - {$ref: "#/$defs/positive"}
          - {type: "null"}
      infimum_k_max: {$ref: "#/$defs/positive"}
      backoff: {$ref: "#/$defs/positive"}
      lmi_margin: {type: number, minimum: 0}
      xn_rtol: {type: number, minimum: 0}
      certificate:
        type: object
        additionalProperties: false
        properties:
          refine: {type: integer, minimum: 1}
          random_points: {type: integer, minimum: 0}
      Ts_s: {$ref: "#/$defs/positive"}
      solver_options:
        type: object
        additionalProperties: false
        properties:
          CLARABEL: {type: object}
          SCS: {type: object}
  lpv_basis:
    type: array
    items:
      type: string
      pattern: "^(one|(cos|sin)_rho[1-9][0-9]*)$"
    minItems: 1
  matrix:
    type: array
    items:
      type: array
      items: {type: number}

properties:
  model:
    type: object
    additionalProperties: false
    required: [parameters]
    properties:
      parameters: {type: string}
  plant:
    type: object
    additionalProperties: false
    required: [kind]
    properties:
      kind: {enum: [nominal, scaled, payload]}
      mass_scale: {$ref: "#/$defs/positive"}
      inertia_scale: {$ref: "#/$defs/positive"}
      friction_scale: {$ref: "#/$defs/positive"}
      payload_kg: {type: number, minimum: 0}
  simulation:
    type: object
    additionalProperties: false
    required: [Ts, substeps]
    properties:
      Ts: {$ref: "#/$defs/positive"}
      substeps: {type: integer, minimum: 1}
  brakes:
    type: object
    additionalProperties: false
    required: [stiffness_Nm_per_rad, damping_ratio, lag_s]
    properties:
      stiffness_Nm_per_rad: {$ref: "#/$defs/positive"}
      damping_ratio: {type: number, minimum: 0}
      lag_s: {$ref: "#/$defs/positive"}
  seed: {type: integer, minimum: 0}
  experiments:
    type: object
    additionalProperties: false
    required: [fully_actuated, underactuated, fault_no_brakes, fault_brakes, markov_fault]
    properties:
      fully_actuated:
        type: object
        additionalProperties: false
        required: [q0_deg, qf_deg, durations_s, t_end_s, disturbance]
        properties:
          q0_deg: {$ref: "#/$defs/vec3"}
          qf_deg: {$ref: "#/$defs/vec3"}
          durations_s: {$ref: "#/$defs/vec3"}
          t_end_s: {$ref: "#/$defs/positive"}
          disturbance: {$ref: "#/$defs/disturbance"}
      underactuated:
        type: object
        additionalProperties: false
        required: [q0_deg, qf_deg, phase1_durations_s, phase2_durations_s, t_end_s,
                   settle_tol_deg, settle_tol_deg_s, disturbance]
        properties:
          q0_deg: {$ref: "#/$defs/vec3"}
          qf_deg: {$ref: "#/$defs/vec3"}
          phase1_durations_s: {$ref: "#/$defs/vec2"}
          phase2_durations_s: {$ref: "#/$defs/vec2"}
          t_end_s: {$ref: "#/$defs/positive"}
          settle_tol_deg: {$ref: "#/$defs/positive"}
          settle_tol_deg_s: {$ref: "#/$defs/positive"}
          disturbance: {$ref: "#/$defs/disturbance"}
      fault_no_brakes: &fault
        type: object
        additionalProperties: false
        required: [q0_deg, qf_deg, durations_s, fault_joint, fault_time_s,
                   phase1_durations_s, phase2_durations_s, t_end_s,
                   settle_tol_deg, settle_tol_deg_s]
        properties:
          q0_deg: {$ref: "#/$defs/vec3"}
          qf_deg: {$ref: "#/$defs/vec3"}
          durations_s: {$ref: "#/$defs/vec3"}
          fault_joint: {enum: [2]}
          fault_time_s: {$ref: "#/$defs/positive"}
          brake_time_s: {$ref: "#/$defs/positive"}
          phase1_durations_s: {$ref: "#/$defs/vec2"}
          phase2_durations_s: {$ref: "#/$defs/vec2"}
          t_end_s: {$ref: "#/$defs/positive"}
          settle_tol_deg: {$ref: "#/$defs/positive"}
          settle_tol_deg_s: {$ref: "#/$defs/positive"}
      fault_brakes:
        <<: *fault
        required: [q0_deg, qf_deg, durations_s, fault_joint, fault_time_s, brake_time_s,
                   phase1_durations_s, phase2_durations_s, t_end_s,
                   settle_tol_deg, settle_tol_deg_s]
      markov_fault:
        type: object
        additionalProperties: false
        required: [q0_deg, qf_deg, durations_s, fault_joint, fault_time_s, t_end_s, Ts,
                   settle_tol_deg, settle_tol_deg_s]
        properties:
          q0_deg: {$ref: "#/$defs/vec3"}
          qf_deg: {$ref: "#/$defs/vec3"}
          durations_s: {$ref: "#/$defs/vec3"}
          fault_joint: {enum: [2]}
          fault_time_s: {$ref: "#/$defs/positive"}
          t_end_s: {$ref: "#/$defs/positive"}
          Ts: {$ref: "#/$defs/positive"}
          settle_tol_deg: {$ref: "#/$defs/positive"}
          settle_tol_deg_s: {$ref: "#/$defs/positive"}
  game_theory:
    type: object
    additionalProperties: false
    required: [AAA, APA_u, APA_l]
    properties:
      AAA: {$ref: "#/$defs/gt_phase"}
      APA_u: {$ref: "#/$defs/gt_phase"}
      APA_l: {$ref: "#/$defs/gt_phase"}
  quasi_lpv:
    type: object
    additionalProperties: true
    required: [solver, AAA, APA_u, APA_l]
    properties:
      solver: {enum: [CLARABEL, SCS]}
      AAA: {$ref: "#/$defs/lpv_phase"}
      APA_u: {$ref: "#/$defs/lpv_phase"}
      APA_l: {$ref: "#/$defs/lpv_phase"}
  markov:
    type: object
    additionalProperties: false
    required: [Ts, transition, pd_gains]
    properties:
      Ts: {$ref: "#/$defs/positive"}
      transition: {type: string}
      points_deg: {$ref: "#/$defs/vec2"}
      area_boundary_deg: {type: number}
      gamma_bisection_tol: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
      gamma_max: {$ref: "#/$defs/positive"}
      riccati_tol: {$ref: "#/$defs/positive"}
      riccati_max_iter: {type: integer, minimum: 1}
      pd_discretization: {enum: [sampled, continuous]}
      performance_output: {enum: [torque, input]}
      padding: {enum: [hold, zero]}
      pd_gains:
        type: object
        required: [AAA, APA_u, APA_l]
        additionalProperties: false
        properties:
          AAA: {type: object, required: [KP, KD], properties: {KP: {$ref: "#/$defs/matrix"}, KD: {$ref: "#/$defs/matrix"}}}
          APA_u: {type: object, required: [KP, KD], properties: {KP: {$ref: "#/$defs/matrix"}, KD: {$ref: "#/$defs/matrix"}}}
          APA_l: {type: object, required: [KP, KD], properties: {KP: {$ref: "#/$defs/matrix"}, KD: {$ref: "#/$defs/matrix"}}}
  figures:
    type: object
    additionalProperties: false
    required: [style]
    properties:
      style:
        type: object
        additionalProperties: false
        properties:
          width_in: {$ref: "#/$defs/positive"}
          height_in: {$ref: "#/$defs/positive"}
          dpi: {type: integer, minimum: 20}
          font_size: {$ref: "#/$defs/positive"}
          line_width: {$ref: "#/$defs/positive"}
    patternProperties:
      "^fig(0[2-9]|1[0-9]|2[01])$":
        type: object
        additionalProperties: false
        properties:
          xlim: {$ref: "#/$defs/vec2"}
          ylim: {$ref: "#/$defs/vec2"}
          show_reference: {type: boolean}
          show_events: {type: boolean}
          legend: {type: boolean}
          title: {type: string}
          width_in: {$ref: "#/$defs/positive"}
          height_in: {$ref: "#/$defs/positive"}
  compare:
    type: object
    additionalProperties: false
    required: [reference_dir, rel_tol]
    properties:
      reference_dir: {type: string}
      rel_tol: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
