# Tiny version of every study, for the workflow tests (tests/workflow/) and a quick check:
#   snakemake --profile workflow/profiles/default --configfile config/test.yaml
# A --configfile replaces config/config.yaml (it is not merged over it): this file is the whole
# tiny study, with the same keys as config/config.yaml; see that file for the meaning and unit
# of every key. Each study has 1-3 chunks so the fan-out, the merge and the resume are all
# exercised. Its cost, measured: benchmarks/out/tiny_study.txt (207 s of CPU for 50 jobs).
model:
  n_modes: 6          # [1]
  n_phase: 32         # [1] coarse cycle means: enough for a smoke test
  n_strips: 4         # [1]
  material:
    density: 2000.0             # [kg/m^3]
    youngs_modulus: 4.546e+8    # [Pa]
    loss_factor: 0.045          # [1]
    strain_scale: 1.0e-5        # [1]
    permittivity: 3.0e-2        # [F/m]
  aero:
    air_density: 1.225          # [kg/m^3]
    zero_lift_angle: 0.0        # [deg]
    suction_efficiency: 0.98    # [1]
    friction: laminar           # [1]
    kinematic_viscosity: 1.5e-5 # [m^2/s]
    moment_coefficient: 0.0     # [1]
    stall_angle_max: 13.0       # [deg]
    stall_angle_min: null       # [deg]
    crossflow_drag: 1.98        # [1]
    exact_theodorsen: false
    finite_span: true

execution:
  debug_delay_s: 0.0  # [s] TEST AID ONLY (the resume test raises it in its own copy)
  max_points: 10000000  # [1] per study
  max_core_hours: 24.0  # [h] per study

studies:
  frequency_response:
    kind: frequency_response
    enabled: true
    species: [sympetrum_frequens, validation_beam]
    voltage: 1.0                                # [V]
    frequency: {min: 2.0, max: 30.0, step: 2.0}   # [Hz] 15 values
    chunk_size: 100                             # [points/job] 30 points: 1 job

  operating_grid:
    kind: operating_grid
    enabled: true
    species: [anax_parthenope_julius, sympetrum_frequens]
    method: [section75, strip]
    voltage: {values: [1.0, 5.0]}               # [V]
    pitch: {min: 0.0, max: 12.0, step: 6.0}     # [deg] 3 values
    speed: {min: 2.0, max: 6.0, step: 2.0}      # [m/s] 3 values
    chunk_size: 30                              # [points/job] 72 points: 3 jobs

  material_sweeps:
    kind: material_sweeps
    enabled: true
    species: [anax_parthenope_julius, sympetrum_frequens]
    method: [section75]
    voltage: 1.0                    # [V]
    pitch: 6.5                      # [deg]
    speed:                          # [m/s]
      anax_parthenope_julius: 5.1
      sympetrum_frequens: 4.0
    parameters:
      youngs_modulus: {factor: {min: 0.5, max: 2.0, num: 3, scale: log}}
      thickness: {factor: {min: 0.8, max: 1.25, num: 3, scale: log}}
      clamp_length: {value: {values: [0.0, 0.002]}}   # [m]
    two_way:
      - [youngs_modulus, thickness]
    chunk_size: 20                  # [points/job] 2 x 1 x 17 cases = 34 points: 2 jobs

  monte_carlo:
    kind: monte_carlo
    enabled: true
    species: [sympetrum_frequens]
    method: [section75]
    n_samples: 16                   # [1] a power of two for sobol
    design: sobol
    seed: 12345
    voltage: {values: [1.0, 5.0]}   # [V]
    pitch: {values: [6.5]}          # [deg]
    speed: {values: [3.0, 5.0]}     # [m/s]
    parameters:
      youngs_modulus: {distribution: lognormal, mean: 1.0, cov: 0.10}
      thickness: {distribution: normal, mean: 1.0, cov: 0.05}
      loss_factor: {distribution: truncnorm, mean: 1.0, cov: 0.2, lower: 0.5, upper: 1.5}
      suction_efficiency: {distribution: uniform, lower: 0.5, upper: 1.0, relative: false}
    chunk_size: 32                  # [points/job] 16 x 4 = 64 points: 2 jobs

uncertainty:
  enabled: true
  study: monte_carlo
  variables: [lift, thrust, net_lift_pair]
  positive: [net_lift_pair, thrust]
  quantiles: [0.05, 0.5, 0.95]
  conf_level: 0.95
  interval: wilson
  cov_tol: 0.01
  atol: {net_lift_pair: 1.0e-4, thrust: 1.0e-5}

surrogates:
  enabled: true
  study: monte_carlo
  species: null                 # the study's: sympetrum_frequens
  method: section75
  targets: {lift: auto, thrust: false, net_lift_pair: false}
  inputs:
    quantile: 1.0e-3            # [1]
    voltage: {min: 1.0, max: 5.0}   # [V]
    speed: {min: 3.0, max: 5.0}     # [m/s]
    pitch: null                 # [deg] the study's 6.5
  design: {kind: lhs, n_train: 40, n_test: 20, n_candidates: 64, seed: 20240612}
  refine: {rounds: 1, batch_size: 8}
  gp: {nu: 2.5, n_starts: 2, seed: 0, length_scale_bounds: [1.0e-2, 1.0e+3], constant_bounds: [1.0e-3, 1.0e+4], noise_bounds: [1.0e-8, 1.0e-1], variance_calibration: loo}

fidelity:
  enabled: true
  study: monte_carlo
  species: null                 # the study's: sympetrum_frequens
  kinematics: rigid
  uvlm: {n_chordwise: 2, n_spanwise: 2, steps_per_cycle: 8, n_cycles: 1, time_extrapolation: false}
  inputs:
    quantile: 1.0e-3            # [1]
    voltage: {min: 0.6, max: 1.2}   # [V] attached flow at these speeds; holds the sensitivity point's 1 V
    speed: {min: 4.0, max: 6.0}     # [m/s]
    pitch: null                 # [deg] the study's 6.5
  design: {kind: lhs, n_train: 8, n_test: 4, seed: 20240613}
  operating_points: {enabled: true, voltage: [1.0], speed: [3.0, 5.0], pitch: null}   # 1 UVLM job
  points_per_job: 2             # [1] 6 UVLM jobs
  targets: [lift, thrust]
  attached_min: 1.0
  max_iterations: 5
  gp: {nu: 2.5, n_starts: 2, seed: 0, length_scale_bounds: [1.0e-2, 1.0e+3], constant_bounds: [1.0e-3, 1.0e+4], noise_bounds: [1.0e-8, 1.0e-1], variance_calibration: loo}
  sobol: {enabled: true, targets: [thrust, lift], n_base: 64, n_realizations: 4, n_bootstrap: 10, conf_level: 0.95, seed: 7, coverage_min: 0.75}

sensitivity:
  enabled: true
  study: monte_carlo
  species: [sympetrum_frequens]
  method: section75
  targets: [net_lift_pair, lift, thrust]
  operating_point:
    voltage: 1.0              # [V]
    pitch: 6.5                # [deg]
    speed: {sympetrum_frequens: 4.0}   # [m/s]
  sobol: {n_base: 64, n_base_surrogate: 128, n_bootstrap: 20, conf_level: 0.95, seed: 7, nonfinite: "nan"}
  morris: {n_trajectories: 8, num_levels: 4}
  maps:
    n_base: 32
    voltage: {values: [1.0, 5.0]}       # [V]
    speed: {values: [3.0, 5.0]}         # [m/s]
    chunk_size: 16384
  surrogate: true
  surrogate_source: auto
  surrogate_gate: {q2_min: 0.9, n_check: 32, seed: 3}
  posterior: {n_realizations: 8, seed: 11}
  local_surrogate:
    n_train: 32
    design: lhs
    quantile: 1.0e-6
    seed: 5
    gp: {nu: 2.5, n_starts: 1, seed: 0, length_scale_bounds: [1.0e-2, 1.0e+3], constant_bounds: [1.0e-3, 1.0e+4], noise_bounds: [1.0e-8, 1.0e-1], variance_calibration: loo}

calibration:
  enabled: true
  species: [anax_parthenope_julius, sympetrum_frequens]
  parameters: [youngs_modulus, strain_scale]
  bounds: {}
  weights: {}
  per_species_in_joint: []
  n_starts: 1
  seed: 0
  max_nfev: 20
  method: section75

design:
  enabled: true
  method: section75
  bounds:                     # a part of the default box about its self-propelled front, where
                              # ~0.1 % of the box is feasible (the default box: ~3e-5)
    length: {min: 0.025, max: 0.060}        # [m]
    width: {min: 0.005, max: 0.012}         # [m]
    thickness: {min: 1.5e-4, max: 4.5e-4}   # [m]
    clamp_length: {min: 0.0, max: 0.002}    # [m]
    voltage: {min: 3.0, max: 7.0}           # [V]
    pitch: {min: 3.0, max: 8.0}             # [deg]
    speed: {min: 3.5, max: 7.0}             # [m/s]
  objectives:
    - {output: net_lift_pair, sense: max}
    - {output: power_pair, sense: min}
  constraints: {max_flapping_angle: 20.0}   # [deg]
  seed: 11
  sample: {design: sobol, n_geometries: 256, n_conditions: 32, chunk_size: 4096}  # 2 jobs
  polish:                     # small, but enough that no random feasible design of the box
                              # dominates the main front by > 1 % (tests/workflow/test_design_rules.py)
    rounds: 2
    max_centers: 16
    max_starts: 1
    refine_rounds: 12
    refine_n_local: 32
    converge_rounds: 20
    converge_n_local: 16
    slsqp_max_iter: 10
  robustness: {study: monte_carlo, n_samples: 32, design: sobol, conf_level: 0.95, interval: wilson}
  lowest_voltage: {n_length: 2, n_width: 2, n_thickness: 2, n_voltage: 9, n_pitch: 3, n_speed: 3, n_bisect: 4}
  species: [anax_parthenope_julius, sympetrum_frequens]
  operating_point:
    voltage: 1.0              # [V]
    pitch: 6.5                # [deg]
    speed: {anax_parthenope_julius: 5.1, sympetrum_frequens: 4.0}   # [m/s]
  uvlm: {enabled: true, n_chordwise: 2, n_spanwise: 4, steps_per_cycle: 16, n_cycles: 1}  # coarse
  mf:                         # a small search: 12 runs in round 0 (3 jobs), one round of 2 (1 job)
    enabled: true
    n_initial: 8
    n_holdout: 4
    n_candidates: 256
    rounds: 1
    batch_size: 2
    points_per_job: 4
    seed: 5
    calibrate: true
    max_iterations: 3
    gp: {nu: 2.5, n_starts: 1, seed: 0, length_scale_bounds: [1.0e-2, 1.0e+3], constant_bounds: [1.0e-3, 1.0e+4], noise_bounds: [1.0e-8, 1.0e-1], variance_calibration: loo}
    uvlm: {n_chordwise: 2, n_spanwise: 4, steps_per_cycle: 16, n_cycles: 1, time_extrapolation: false}
