# Tiny version of every study, for the workflow tests (tests/workflow/) and a quick check. An
# OVERLAY of config/config.yaml: name both, in this order (a single --configfile would replace
# config/config.yaml as a whole study, and this file alone is not one):
#   snakemake --profile workflow/profiles/default --configfile config/config.yaml config/test.yaml
# It holds only what the tiny study changes; see config/config.yaml for the meaning and unit of
# every key. The files merge as the README's "Add an overlay" says (mappings key by key, lists
# and values replace); a mapping holding `_replace: true` replaces the one beneath instead (its
# keys are the tiny study's whole set: fewer species, parameters or targets). Python reads the
# same merge with ipmc.study.config.load_configs. Each study has 1-3 chunks so the fan-out, the
# merge and the resume are all exercised. Its cost, measured: benchmarks/out/tiny_study.txt.
model:
  n_phase: 32         # [1] coarse cycle means: enough for a smoke test
  n_strips: 4         # [1]

studies:
  frequency_response:
    species: [sympetrum_frequens, validation_beam]
    frequency: {min: 2.0, max: 30.0, step: 2.0}   # [Hz] 15 values
    chunk_size: 100                             # [points/job] 30 points: 1 job

  operating_grid:
    species: [anax_parthenope_julius, sympetrum_frequens]
    voltage: {min: 1.0, max: 5.0, step: 4.0}    # [V] 2 values: 1 and 5
    pitch: {min: 0.0, max: 12.0, step: 6.0}     # [deg] 3 values
    speed: {min: 2.0, max: 6.0, step: 2.0}      # [m/s] 3 values
    chunk_size: 30                              # [points/job] 72 points: 3 jobs

  material_sweeps:
    species: [anax_parthenope_julius, sympetrum_frequens]
    method: [section75]
    speed:                          # [m/s]
      _replace: true
      anax_parthenope_julius: 5.1
      sympetrum_frequens: 4.0
    parameters:
      _replace: true
      youngs_modulus: {factor: {min: 0.5, max: 2.0, num: 3, scale: log}}
      thickness: {factor: {min: 0.8, max: 1.25, num: 3, scale: log}}
      clamp_length: {value: {values: [0.0, 0.002]}}   # [m]
    two_way:
      - [youngs_modulus, thickness]
    chunk_size: 20                  # [points/job] 2 x 1 x 17 cases = 34 points: 2 jobs

  monte_carlo:
    species: [sympetrum_frequens]
    method: [section75]
    n_samples: 16                   # [1] a power of two for sobol
    seed: 12345
    voltage: {values: [1.0, 5.0]}   # [V]
    speed: {values: [3.0, 5.0]}     # [m/s]
    parameters:
      _replace: true
      youngs_modulus: {distribution: lognormal, mean: 1.0, cov: 0.10}
      thickness: {distribution: normal, mean: 1.0, cov: 0.05}
      loss_factor: {distribution: truncnorm, mean: 1.0, cov: 0.2, lower: 0.5, upper: 1.5}
      suction_efficiency: {distribution: uniform, lower: 0.5, upper: 1.0, relative: false}
    chunk_size: 32                  # [points/job] 16 x 4 = 64 points: 2 jobs

uncertainty:
  variables: [lift, thrust, net_lift_pair]

surrogates:
  targets: {_replace: true, lift: auto, thrust: false, net_lift_pair: false}
  inputs:
    voltage: {min: 1.0, max: 5.0}   # [V]
    speed: {min: 3.0, max: 5.0}     # [m/s]
  design: {n_train: 40, n_test: 20, n_candidates: 64}
  refine: {rounds: 1, batch_size: 8}
  gp: {n_starts: 2}

fidelity:
  uvlm: {n_chordwise: 2, n_spanwise: 2, steps_per_cycle: 8, n_cycles: 1, time_extrapolation: false}
  inputs:
    voltage: {min: 0.6, max: 1.2}   # [V] attached flow at these speeds; holds the sensitivity point's 1 V
    speed: {min: 4.0, max: 6.0}     # [m/s]
  design: {n_train: 8, n_test: 4}
  points_per_job: 4             # [1] 3 UVLM jobs (+ 1 of the operating points): each job start
                                # imports PteraSoftware (1.8 s CPU here: `python -c "import
                                # pterasoftware"`), so fewer, larger blocks
  targets: [lift, thrust]
  max_iterations: 5
  gp: {n_starts: 2}
  sobol: {targets: [thrust, lift], n_base: 64, n_realizations: 4, n_bootstrap: 10}

sensitivity:
  species: [sympetrum_frequens]
  operating_point:
    speed: {_replace: true, sympetrum_frequens: 4.0}   # [m/s]
  sobol: {n_base: 64, n_base_surrogate: 128, n_bootstrap: 20}
  morris: {n_trajectories: 8}
  maps:
    n_base: 32
    voltage: {values: [1.0, 5.0]}       # [V]
    speed: {values: [3.0, 5.0]}         # [m/s]
  surrogate_gate: {n_check: 32}
  posterior: {n_realizations: 8}
  local_surrogate:
    n_train: 32
    gp: {n_starts: 1}

calibration:
  species: [anax_parthenope_julius, sympetrum_frequens]
  parameters: [youngs_modulus, strain_scale]
  n_starts: 1
  max_nfev: 20

design:
  bounds:                     # a part of the default box about its self-propelled front, where
                              # ~0.1 % of the box is feasible (the default box: ~3e-5)
    length: {min: 0.025, max: 0.060}        # [m]
    width: {min: 0.005, max: 0.012}         # [m]
    thickness: {min: 1.5e-4, max: 4.5e-4}   # [m]
    clamp_length: {min: 0.0, max: 0.002}    # [m]
    voltage: {min: 3.0, max: 7.0}           # [V]
    pitch: {min: 3.0, max: 8.0}             # [deg]
    speed: {min: 3.5, max: 7.0}             # [m/s]
  constraints: {max_flapping_angle: 20.0}   # [deg]
  seed: 11
  sample: {n_geometries: 256, n_conditions: 32, chunk_size: 4096}  # 2 jobs
  polish:                     # small, but enough that no random feasible design of the box
                              # dominates the main front by > 1 % (tests/workflow/test_design_rules.py)
    max_centers: 16
    max_starts: 1
    refine_rounds: 12
    refine_n_local: 32
    converge_rounds: 20
    converge_n_local: 16
    slsqp_max_iter: 10
  robustness: {n_samples: 32}
  lowest_voltage: {n_length: 2, n_width: 2, n_thickness: 2, n_voltage: 9, n_pitch: 3, n_speed: 3, n_bisect: 4}
  species: [anax_parthenope_julius, sympetrum_frequens]
  operating_point:
    speed: {_replace: true, anax_parthenope_julius: 5.1, sympetrum_frequens: 4.0}   # [m/s]
  uvlm: {n_chordwise: 2, n_spanwise: 4, steps_per_cycle: 16, n_cycles: 1}  # coarse
  mf:                         # a small search: 12 runs in round 0 (3 jobs), one round of 2 (1 job)
    n_initial: 8
    n_holdout: 4
    n_candidates: 256
    rounds: 1
    batch_size: 2
    points_per_job: 4
    seed: 5
    max_iterations: 3
    gp: {n_starts: 1}
    uvlm: {n_chordwise: 2, n_spanwise: 4, steps_per_cycle: 16, n_cycles: 1, time_extrapolation: false}
