# Default parametric study of the IPMC flapping wing
# (`snakemake --profile workflow/profiles/default`, or `make study`).
#
# Checked before any job starts against workflow/schemas/config.schema.yaml (strict: unknown
# keys, wrong types, out-of-range values and inconsistent ranges stop the run) and by
# ipmc/study/config.py (min <= max, whole number of steps, Sobol sample counts, cross-references).
# Units: SI, except angles in degrees [deg]. YAML reads 1e-5 as a string: write 1.0e-5.
#
# Axes take one of three forms:
#   {values: [v1, v2, ...]}        explicit, strictly increasing
#   {min: a, max: b, step: s}      linear, both ends included, b - a a whole number of steps
#   {min: a, max: b, num: n}       n values, `scale: linear` (default) or `scale: log`
#
# Each entry of `studies` is one cube, results/cubes/{name}.nc; its `kind` says what it
# computes. Add a study by adding an entry (any name, any kind); `enabled: false` leaves it
# out of `snakemake` (all), but `snakemake results/cubes/{name}.nc` still builds it.

# ------------------------------------------------------------------------------------------
# The nominal model shared by every study (docs/model.md). Studies vary inputs around it.
# ------------------------------------------------------------------------------------------
model:
  n_modes: 6          # [1] assumed clamped-free modes of the structure (model.md sec. 1: >= 4)
  n_phase: 180        # [1] phases per flapping cycle for the cycle means (model.md sec. 2)
  n_strips: 20        # [1] span strips of the `strip` method (model.md sec. 3)
  coupling: aeroelastic  # the wing's motion: aeroelastic (two-way: the beam carries the strip
                         # loads, docs/model.md sec. 3.8) | none (in vacuo: the seed's one-way
                         # procedure; the air does no work on the beam)
  balance:            # the coupled solve's harmonic balance (docs/model.md sec. 3.8.3)
    n_stations: 8       # [1] Gauss stations of the nonlinear remainder's projection
    n_phase: 16         # [1] phases of the first harmonic at stations attached over the cycle
    n_arc: 8            # [1] Gauss phases per arc between the stall crossings
    tolerance: 1.0e-10  # [1] relative change of the modal coordinates: converged
    max_iterations: 60  # [1] then a point that has not converged is masked
  material:           # ipmc.physics.material.IPMC
    density: 2000.0             # [kg/m^3] IPMC density rho (seed sec. 4)
    youngs_modulus: 4.546e+8    # [Pa] storage modulus Y: validation beam resonates at 16 Hz
    loss_factor: 0.045          # [1] hysteretic loss factor eta, c11 = Y (1 + j eta)
    strain_scale: 1.0e-5        # [1] k_d scaling the seed's strain coefficient (eq. 42)
    permittivity: 3.0e-2        # [F/m] dielectric permittivity eps33
  aero:               # ipmc.physics.aero.AeroParams (DeLaurier 1993 strip theory)
    air_density: 1.225          # [kg/m^3] sea-level standard air
    zero_lift_angle: 0.0        # [deg] alpha0 of the section (0: flat IPMC plate)
    suction_efficiency: 0.98    # [1] leading-edge suction efficiency eta_s (DeLaurier)
    friction: laminar           # [1] skin friction: `laminar` (Blasius plate) or a constant
    kinematic_viscosity: 1.5e-5 # [m^2/s] of air, for the laminar friction's Reynolds number
    moment_coefficient: 0.0     # [1] Cmac about the aerodynamic centre (flat plate: 0)
    stall_angle_max: 13.0       # [deg] upper dynamic-stall angle of alpha_LE (null: none)
    stall_angle_min: null       # [deg] lower dynamic-stall angle (null: no lower stall)
    crossflow_drag: 1.98        # [1] cross-flow drag coefficient of the separated plate
    exact_theodorsen: false     # exact Theodorsen C(k) instead of Scherer's rational form
    finite_span: true           # Jones' finite-span factor and downwash (false: 2-D section)

# ------------------------------------------------------------------------------------------
# How jobs run (never what they compute; not part of the cubes' config_sha256)
# ------------------------------------------------------------------------------------------
execution:
  debug_delay_s: 0.0  # [s] TEST AID ONLY: each chunk job sleeps this long (resume test). Keep 0.
  # Caps per study, checked before any job starts (ipmc.study.cost): a study estimated above
  # either is refused with its estimate of points, jobs, CPU time and disk. Raise them here
  # for a bigger study on a bigger machine.
  max_points: 10000000  # [1] design points (~170 bytes each of shards and cube, uncompressed)
  max_core_hours: 24.0  # [h] CPU time of one core (measured cost per point and method)

# ------------------------------------------------------------------------------------------
# Studies: name -> study. `chunk_size` [points per job] is chosen so a job takes seconds.
# ------------------------------------------------------------------------------------------
studies:
  # Tip response vs drive frequency at 1 V (the seed's Figs 4 and 8). The half-power width
  # of the first peak is ~ loss_factor x f1 (0.38 Hz for Sympetrum at 8.4 Hz), so a 0.025 Hz
  # step puts >= 15 points across each peak.
  frequency_response:
    kind: frequency_response
    enabled: true
    species: [aeshna_multicolor, anax_parthenope_julius, sympetrum_frequens, validation_beam]
    voltage: 1.0                                # [V] drive amplitude
    frequency: {min: 0.5, max: 40.0, step: 0.025}  # [Hz] 1581 frequencies
    chunk_size: 20000                           # [points/job] 6324 points: one job

  # Every performance output on species x method x voltage x pitch x speed: the cube the
  # seed's Figs 11-15 are slices of (pitch 6.5 deg, speed 3 m/s, voltage 1 and 5 V).
  operating_grid:
    kind: operating_grid
    enabled: true
    species: [aeshna_multicolor, anax_parthenope_julius, sympetrum_frequens]
    method: [section75, strip]                  # seed's 3/4-span section; elastic strips
    voltage: {min: 0.5, max: 7.0, step: 0.5}    # [V] 14 values; EMI-Tf IPMCs work up to 7 V
    pitch: {min: 0.0, max: 15.0, step: 0.25}    # [deg] 61 values
    speed: {min: 1.0, max: 10.0, step: 0.1}     # [m/s] 91 values
    chunk_size: 48000                           # [points/job] 466284 points: 10 jobs

  # One-at-a-time and two-way sweeps about each species' nominal design, at the seed's
  # operating condition: pitch 6.5 deg (its cruise choice, seed sec. 5), 1 V, and per species
  # the speed of maximum lift the seed reports at 6.5 deg (seed sec. 5, Figs 13-14).
  material_sweeps:
    kind: material_sweeps
    enabled: true
    species: [aeshna_multicolor, anax_parthenope_julius, sympetrum_frequens]
    method: [section75, strip]
    voltage: 1.0                    # [V]
    pitch: 6.5                      # [deg]
    speed:                          # [m/s] per species, the seed's speed of max lift
      aeshna_multicolor: 7.1
      anax_parthenope_julius: 5.1
      sympetrum_frequens: 4.0
    parameters:                     # name -> {factor: axis [1] on the nominal} | {value: axis [SI]}
      youngs_modulus: {factor: &factor {min: 0.5, max: 2.0, num: 25, scale: log}}
      loss_factor: {factor: *factor}
      strain_scale: {factor: *factor}
      permittivity: {factor: *factor}  # enters charge/current only (model.md sec. 1)
      density: {factor: *factor}
      thickness: {factor: *factor}
      length: {factor: *factor}
      width: {factor: *factor}
      clamp_length: {value: {min: 0.0, max: 0.01, num: 21}}  # [m] nominal 0, so absolute
    # one_at_a_time: [...]          # default: every key of `parameters`
    two_way:                        # full grids of pairs (first varies slowest)
      - [youngs_modulus, thickness]   # stiffness EI ~ Y h^3 against the actuation moment
      - [length, width]               # planform: frequency ~ 1/L^2, aspect ratio 2 L / b
      - [strain_scale, loss_factor]   # actuation against damping at resonance
    chunk_size: 4000                # [points/job] 3 x 2 x 2096 cases = 12576 points: 4 jobs

  # Uncertainty propagation: N samples of uncertain inputs (independent marginals) on a small
  # voltage x speed grid. Relative draws multiply the nominal (so mean 1.0); absolute draws
  # are the value itself. Justification of the defaults:
  #   youngs_modulus lognormal CoV 10 %: batch-to-batch modulus scatter of Nafion-based IPMCs,
  #     positive by construction;
  #   strain_scale lognormal CoV 20 %: the actuation strain is the least repeatable IPMC
  #     property (electrode and solvent uptake), positive;
  #   loss_factor lognormal CoV 20 %: damping is poorly known and positive;
  #   density normal CoV 3 %, thickness normal CoV 5 %: manufacturing tolerances of a cast
  #     membrane (0.3 mm +- 15 um);
  #   length, width normal CoV 1 %: cutting tolerance (~0.5 mm on 40-67 mm);
  #   suction_efficiency uniform 0.5-1: DeLaurier's eta_s is a modelling choice (0.98 is his
  #     value for rigid sections, a thin flexible plate recovers less suction).
  monte_carlo:
    kind: monte_carlo
    enabled: true
    species: [aeshna_multicolor, anax_parthenope_julius, sympetrum_frequens]
    method: [section75, strip]
    n_samples: 4096                 # [1] N; a power of two for the Sobol design
    design: sobol                   # random | lhs | sobol (scipy.stats.qmc, scrambled)
    seed: 20240611                  # [1] seed of the design (recorded in the cube)
    voltage: {values: [1.0, 3.0, 5.0, 7.0]}   # [V]
    pitch: {values: [6.5]}                    # [deg] the seed's cruise pitch
    speed: {values: [2.0, 4.0, 6.0, 8.0]}     # [m/s]
    parameters:
      youngs_modulus: {distribution: lognormal, mean: 1.0, cov: 0.10}
      strain_scale: {distribution: lognormal, mean: 1.0, cov: 0.20}
      loss_factor: {distribution: lognormal, mean: 1.0, cov: 0.20}
      density: {distribution: normal, mean: 1.0, cov: 0.03}
      thickness: {distribution: normal, mean: 1.0, cov: 0.05}
      length: {distribution: normal, mean: 1.0, cov: 0.01}
      width: {distribution: normal, mean: 1.0, cov: 0.01}
      suction_efficiency: {distribution: uniform, lower: 0.5, upper: 1.0, relative: false}
    chunk_size: 32768               # [points/job] 3 x 2 x 4096 x 16 = 393216 points: 12 jobs

# ------------------------------------------------------------------------------------------
# Stage `uncertainty` (issue 7): statistics of the Monte-Carlo cube, per species and operating
# point -> results/uncertainty/{species}.nc. Runs when enabled and its study is enabled.
# ------------------------------------------------------------------------------------------
uncertainty:
  enabled: true               # false: no uncertainty stage (needed when no monte_carlo study)
  study: monte_carlo          # the monte_carlo study summarised (results/cubes/{study}.nc)
  variables: [frequency, tip_deflection, flapping_angle, lift, thrust, power, efficiency, net_lift_pair]
  positive: [net_lift_pair, thrust]   # P(x > 0) with a binomial interval
  quantiles: [0.05, 0.5, 0.95]        # [1] quantile levels (5/50/95 %)
  conf_level: 0.95                    # [1] level of the P(> 0) intervals
  interval: wilson                    # wilson | clopper_pearson
  cov_tol: 0.01                       # [1] N suffices when se(mean) <= max(cov_tol |mean|, atol)
  atol:                               # [cube unit] absolute floor of that rule (outputs near 0)
    net_lift_pair: 1.0e-4             # [N] ~0.01 gf
    thrust: 1.0e-5                    # [N]

# ------------------------------------------------------------------------------------------
# Stage `surrogate` (issue 6): a Gaussian-process surrogate per species and target over the
# uncertain inputs of `study` plus voltage and speed (and pitch), trained and audited on fresh
# space-filling designs run through the solver (not on the Monte-Carlo cube):
#   results/surrogates/{species}/data.nc         training/test/candidate designs, solver outputs
#   results/surrogates/{species}/{target}.nc     training set + hyperparameters (no pickle)
#   results/surrogates/{species}/{target}.json   audit per refinement round, test predictions,
#                                                training-set sha256, package versions, seeds
# Cost: one fit of 512 points x 10 inputs with 3 restarts and 2 refinement rounds takes
# 10-16 s of one core (5 restarts: 17-26 s, same optimum on lift), so 7 targets x 3 species
# take ~2.5 min on 2 cores.
# ------------------------------------------------------------------------------------------
surrogates:
  enabled: true
  study: monte_carlo          # monte_carlo study supplying the uncertain inputs (distributions),
                              # the species and the nominal model
  species: null               # wings modelled; null: the study's species
  method: section75           # aerodynamic integration of the solver runs: section75 | strip
  targets:                    # modelled output -> log space: auto (if every value > 0) | true | false
    lift: auto                # [N] one wing
    thrust: false             # [N] one wing; can be < 0, so linear
    net_lift_pair: false      # [N] pair of wings minus their weight; can be < 0
    power: auto               # [W] one wing
    frequency: auto           # [Hz] flapping (first-resonance) frequency
    flapping_angle: auto      # [deg]
    tip_deflection: auto      # [m] amplitude
  inputs:
    quantile: 1.0e-3          # [1] box of each uncertain input: [q, 1 - q] quantiles of its marginal
    voltage: {min: 1.0, max: 7.0}   # [V] drive amplitude range
    speed: {min: 2.0, max: 8.0}     # [m/s] flight-speed range
    pitch: null               # [deg] {min, max} makes pitch an input; null: the study's pitch
                              # (fixed when it has one value, else an input over its range)
  design:
    kind: lhs                 # lhs | sobol (every size a power of two) | random (ipmc.study.experiments.unit_design)
    n_train: 512              # [1] training points run through the solver
    n_test: 256               # [1] held-out test points run through the solver (the audit)
    n_candidates: 4096        # [1] refinement candidates (only the picked ones are solved)
    seed: 20240612            # [1] training design; test: seed + 1, candidates: seed + 2
  refine:
    rounds: 2                 # [1] active-refinement rounds (0: none)
    batch_size: 32            # [1] points of largest predictive std solved and added per round
  gp:
    nu: 2.5                   # [1] Matern smoothness: 0.5 | 1.5 | 2.5
    n_starts: 4               # [1] optimiser starts: the initial guess (per refit: the previous
                              # fit) and 3 random ones
    seed: 0                   # [1] seed of the random starts (a refit to n points: seed + n)
    length_scale_bounds: [1.0e-2, 1.0e+3]   # [1] fractions of each input's range
    constant_bounds: [1.0e-3, 1.0e+4]       # [1] signal variance of the normalised target
    noise_bounds: [1.0e-8, 1.0e-1]         # [1] white-noise variance of the normalised target
    variance_calibration: loo # loo: variances rescaled by leave-one-out residuals | ml

# ------------------------------------------------------------------------------------------
# Stage `fidelity`: the UVLM (PteraSoftware, ipmc.physics.uvlm) beside the strip theory, per
# species at a space-filling design over the uncertain inputs of `study` plus voltage and
# speed, points_per_job UVLM points per Snakemake job, and a multi-fidelity surrogate per
# target, UVLM = rho strip + beta + delta(x) (rho, beta: the strip theory's measured bias):
#   results/fidelity/{species}/design.nc        the points, the strip theory's values at each
#   results/fidelity/{species}/uvlm/{block}.json  the UVLM runs of one job
#   results/fidelity/{species}.nc               both fidelities side by side (CF cube)
#   results/fidelity/{species}/{target}.nc      multi-fidelity surrogate (+ .json: its audit)
#   results/fidelity/{species}/operating_points.nc  the nominal wing at operating_points
#   results/fidelity/{species}_sobol.nc         UVLM-level Sobol indices (sobol)
# The UVLM is attached potential flow (no stall): the voltage range keeps most points attached
# in the strip model too (at 7 V Sympetrum flaps by up to 80 deg and separates); separated
# points are left out of the fits and scored apart. Cost: docs/model.md sec. 6.8.
# ------------------------------------------------------------------------------------------
fidelity:
  enabled: true
  study: monte_carlo          # monte_carlo study supplying the uncertain inputs (distributions),
                              # the species and the nominal model
  species: null               # wings run through the UVLM; null: the study's species
  kinematics: rigid           # rigid (root-hinge rotation) beside section75 | elastic beside strip
  uvlm:                       # discretisation (converged defaults: docs/model.md sec. 6.2)
    n_chordwise: 3            # [1] chordwise panels per wing
    n_spanwise: 8             # [1] spanwise panels per wing
    steps_per_cycle: 32       # [1] time steps per flapping cycle (even, >= 16 with extrapolation)
    n_cycles: 2               # [1] cycles per run; the means are over the last
    time_extrapolation: true  # Richardson extrapolation from a second run at half the steps
  inputs:
    quantile: 1.0e-3          # [1] box of each uncertain input: [q, 1 - q] quantiles of its marginal
    voltage: {min: 0.5, max: 2.0}   # [V] drive amplitude range (attached flow for most points)
    speed: {min: 2.0, max: 8.0}     # [m/s] flight-speed range
    pitch: null               # [deg] {min, max} makes pitch an input; null: the study's pitch
  design:
    kind: lhs                 # lhs | sobol (both sizes powers of two) | random
    n_train: 48               # [1] training points per species (points_per_job to a UVLM job)
    n_test: 16                # [1] held-out test points per species (the audit)
    seed: 20240613            # [1] training design; test: seed + 1
  operating_points:           # the species' own operating points at UVLM fidelity: the nominal wing
    enabled: true             # of each species at every voltage x speed, beside the strip theory
    voltage: [1.0]            # [V]   -> results/fidelity/{species}/operating_points.nc
    speed: [3.0, 5.0]         # [m/s]
    pitch: null               # [deg] null: the study's pitch (6.5)
  points_per_job: 16          # [1] UVLM points per Snakemake job (a job's start and PteraSoftware's
                              # import cost about 3 CPU s, a point 1.5-3.4 s)
  targets: [lift, thrust, net_lift_pair, power]   # outputs given a multi-fidelity surrogate
  attached_min: 1.0           # [1] strip attached fraction >= this (to 1e-9): an attached-flow point
  calibrate: true             # intervals scaled by the training points' leave-one-out quantile
  max_iterations: 20          # [1] alternations of GLS (rho, beta) and the GP fit of delta
  gp:                         # the GP of delta (as surrogates.gp)
    nu: 2.5
    n_starts: 4
    seed: 0
    length_scale_bounds: [1.0e-2, 1.0e+3]
    constant_bounds: [1.0e-3, 1.0e+4]
    noise_bounds: [1.0e-8, 1.0e-1]
    variance_calibration: loo
  sobol:                      # UVLM-level Sobol indices at the sensitivity stage's operating points
    enabled: true             # (sensitivity.operating_point; refused outside the inputs box above)
    targets: [net_lift_pair, thrust]   # of `targets`
    n_base: 1024              # [1] N (power of 2): N (D + 2) points per realization
    n_realizations: 50        # [1] joint posterior realizations of the multi-fidelity surrogate
    n_bootstrap: 100          # [1] bootstrap resamples per realization
    conf_level: 0.95          # [1] probability of the posterior intervals
    seed: 7                   # [1] Sobol sequence (the sensitivity stage's); bootstrap + 1, draws + 2
    coverage_min: 0.75        # [1] held-out 90 % coverage below this: "intervals optimistic" (a
                              # correct interval's coverage on 16 test points has s.d. 0.075:
                              # 0.75 is two of those short)

# ------------------------------------------------------------------------------------------
# Stage `sensitivity` (issue 7): which uncertain inputs drive lift, thrust, net lift.
# Inputs and their distributions are those of the `study` (the Monte-Carlo study), sampled in
# the unit cube and mapped through the same inverse CDFs (ipmc.study.experiments.uncertain_inputs).
#   results/sensitivity/{species}.nc       Sobol S1/ST with bootstrap intervals (solver) + Morris;
#                                          with `surrogate`: a surrogate's Q^2 at the operating
#                                          point, its posterior Sobol indices (GP + Monte-Carlo
#                                          error) and their agreement with the solver's
#   results/sensitivity/{species}_maps.nc  ST over the (voltage, speed) grid of `maps`
# A surrogate fitted over a wide box (the surrogate stage's: 1-7 V, 2-8 m/s) can have a global
# R^2 of 0.997 and still miss most of the small variance at one operating point, so its indices
# are used only when its Q^2 on fresh solver points of the analysis's own distribution passes
# `surrogate_gate`; a local GP on the analysis's own inputs is fitted too and the better one used.
# ------------------------------------------------------------------------------------------
sensitivity:
  enabled: true
  study: monte_carlo          # whose `parameters` (distributions) and `model` are used
  species: [aeshna_multicolor, anax_parthenope_julius, sympetrum_frequens]
  method: section75           # aerodynamic integration of the solver runs
  targets: [net_lift_pair, lift, thrust]   # analysed outputs; the first heads the maps
  operating_point:            # where the Sobol and Morris indices are computed
    voltage: 1.0              # [V]
    pitch: 6.5                # [deg] the seed's cruise pitch
    speed:                    # [m/s] per species: the seed's speed of maximum lift
      aeshna_multicolor: 7.1
      anax_parthenope_julius: 5.1
      sympetrum_frequens: 4.0
  sobol:
    n_base: 4096              # [1] N on the solver (power of 2): N (D + 2) runs per species
    n_base_surrogate: 4096    # [1] N of the surrogate's posterior analysis (power of 2): N (D + 2)
                              # points per realization; equal to n_base, the surrogate is analysed
                              # on the solver's own Saltelli sample (same seed)
    n_bootstrap: 100          # [1] bootstrap resamples of the intervals (SALib's default)
    conf_level: 0.95          # [1] confidence level; *_conf are half-widths
    seed: 7                   # [1] scrambled Sobol sequence seed (bootstrap uses seed + 1)
    nonfinite: "nan"          # failed points: "nan" (indices NaN + count) | drop_blocks
  morris:
    n_trajectories: 100       # [1] r trajectories: r (D + 1) runs
    num_levels: 4             # [1] grid levels (even)
  maps:
    n_base: 1024              # [1] N at every grid point (one sample broadcast over the grid)
    voltage: {values: [1.0, 3.0, 5.0, 7.0]}          # [V]
    speed: {values: [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0]}   # [m/s]
    chunk_size: 16384         # [rows/call] memory bound (rows x 40 grid points per call)
  surrogate: true             # also a surrogate's posterior indices, gated and compared with the solver's
  surrogate_source: auto      # global (the surrogate stage's) | local (fitted here) | auto (larger Q^2)
  surrogate_gate:             # accuracy on the analysis's own distribution (operating point fixed)
    q2_min: 0.9               # [1] below this Q^2 the surrogate's indices are shown as not usable
    n_check: 256              # [1] fresh solver points, uncertain inputs i.i.d. from their marginals
    seed: 3                   # [1] seed of the check points
  posterior:                  # ipmc.analysis.sensitivity.posterior_sobol (bootstrap: sobol.n_bootstrap)
    n_realizations: 100       # [1] joint GP realizations on the Saltelli sample
    seed: 11                  # [1] seed of the realizations
  local_surrogate:            # GP over the uncertain inputs only, at the operating point
    n_train: 256              # [1] solver points (~1-2 s of one core per target fit)
    design: lhs               # lhs | sobol | random, space-filling in probability
    quantile: 1.0e-6          # [1] design and box: [q, 1 - q] quantiles of each marginal (wide, so
                              # that almost no Sobol point is clipped onto the box)
    seed: 5                   # [1] seed of the training design
    gp: {nu: 2.5, n_starts: 4, seed: 0, length_scale_bounds: [1.0e-2, 1.0e+3], constant_bounds: [1.0e-3, 1.0e+4], noise_bounds: [1.0e-8, 1.0e-1], variance_calibration: loo}

# ------------------------------------------------------------------------------------------
# Stage `calibration` (issue 7): fit to the seed's numbers (docs/model.md sec. 5), per species
# and jointly (one material) -> results/calibration/{per_species,joint}.json, and the seed
# comparison rerun with the fitted materials -> results/calibration/reproduction.json
# ------------------------------------------------------------------------------------------
calibration:
  enabled: true
  species: [aeshna_multicolor, anax_parthenope_julius, sympetrum_frequens]
  # fitted: youngs_modulus, loss_factor, strain_scale (log scale), clamp_length (linear, from 0);
  # optional: suction_efficiency (log), zero_lift_angle (linear)
  parameters: [youngs_modulus, loss_factor, strain_scale, clamp_length]
  bounds: {}                  # name -> [lower, upper] [SI; deg for zero_lift_angle]; defaults:
                              # Y 0.1-5 GPa, eta 0.005-0.5, k_d 1e-7-1e-3, L_c 0-5 mm
  weights: {}                 # target -> weight over the defaults: 1 for wing_mass,
                              # tip_deflection, frequency, flapping_angle; 0 (reported, not
                              # fitted) for pitch_of_max_lift, max_lift, speed_of_max_lift,
                              # thrust_at_max_lift, net_lift_pair (see ipmc.analysis.calibration)
  per_species_in_joint: []    # parameters with one value per species in the joint fit
  n_starts: 8                 # [1] Latin-hypercube starts (plus the defaults)
  seed: 0                     # [1] seed of the starts
  max_nfev: 200               # [1] evaluation budget per start
  method: section75           # aerodynamic integration of the seed's procedure

# ------------------------------------------------------------------------------------------
# Stage `design`: beyond the three species - which IPMC wing lifts the most for the least
# power while it propels itself, over a box of geometries and operating points (the nominal
# material and aerodynamics of `model`), and how far the species are from it:
#   results/design/front.nc           both fronts (self-propelled main, towed), every design's
#                                     operating point, outputs, flags, robustness; the picks;
#                                     the species at their operating points against the fronts
#   results/design/sample.nc          the evaluated sample (float32), geometry x condition
#   results/design/lowest_voltage.nc  lowest self-propelled lifting voltage per geometry
# Cost on 2 cores: see benchmarks/bench_design.py (the issue's budget: 3 minutes).
# ------------------------------------------------------------------------------------------
design:
  enabled: true
  method: section75           # aerodynamic span integration of every solver run
  structure: large_amplitude  # linear | large_amplitude: points whose linear flapping angle
                              # exceeds the small-slope threshold (the linear beam 5 % off the
                              # Cosserat rod, ipmc/data/validity_limit.json) are re-evaluated by
                              # the in-air fast large-amplitude model (docs/model.md sec. 9.8);
                              # beyond its measured reach a point is on no front
  bounds:                     # the design box [min, max]; min == max fixes a variable
    length: {min: 0.020, max: 0.080}        # [m] free wing length
    width: {min: 0.003, max: 0.015}         # [m] wing width (chord)
    thickness: {min: 1.0e-4, max: 5.0e-4}   # [m] IPMC thickness
    clamp_length: {min: 0.0, max: 0.0}      # [m] fixed at 0: in this model the clamp adds mass
                                            # only (docs/model.md sec. 1), so every optimum has
                                            # L_c = 0; left free (0-10 mm) the polishing did not
                                            # converge it: front designs kept L_c ~ 1.8 mm and
                                            # 4-10 % less net lift at the same power
    voltage: {min: 0.5, max: 7.0}           # [V] EMI-Tf IPMCs work up to 7 V
    pitch: {min: 0.0, max: 15.0}            # [deg] the seed's pitch sweeps
    speed: {min: 1.0, max: 10.0}            # [m/s] the seed's speed sweeps. Kept at 1 m/s
                                            # with the strip-validity mask: at 1 m/s 47.5 % of
                                            # the box's points lie outside hd/U <= 0.5, but
                                            # 43.7 % are inside (benchmarks/validity_strip.py
                                            # --part box; docs/validity.md sec. 6): a raised
                                            # bound would drop those, the mask drops only the
                                            # points outside and design files count them
                                            # (n_outside_strip_validity)
  objectives:                 # the fronts' two objectives (the report's axes are net lift, power)
    - {output: net_lift_pair, sense: max}   # [N] net lift of a pair 2 (lift - m g)
    - {output: power_pair, sense: min}      # [W] aerodynamic input power of a pair
  constraints:                # always: net lift of the pair > 0; thrust >= 0 on the main front
    max_flapping_angle: measured  # [deg] or `measured`: the model's validity limit as measured
                              # against a geometrically exact Cosserat rod (PyElastica),
                              # ipmc/data/validity_limit.json, written by
                              # `benchmarks/validity_limit.py`: with structure linear where the
                              # linear beam's flapping angle is 5 % off the rod's, with
                              # large_amplitude the fast model's reach; beyond it a design is
                              # on no front
  seed: 20240613              # [1] sample: seed, seed + 1, seed + 2; polishing seed + 3;
                              # robustness draws seed + 4
  sample:                     # nested: space-filling geometries x operating points
    design: sobol             # sobol (powers of two) | lhs | random
    n_geometries: 16384       # [1] 2^14 geometries
    n_conditions: 128         # [1] 2^7 operating points each: 2^21 points (two seeds of this
                              # size agreed to 1 % in hypervolume)
    chunk_size: 262144        # [points/job] 2048 geometries: 8 chunk jobs
  polish:                     # per front (one job each): ipmc.analysis.design_search.polish
    rounds: 2                 # [1] the second round added 4.5 % to the main front's hypervolume
    max_centers: 64           # [1] designs refined and converged per round
    max_starts: 4             # [1] SLSQP starts per round
    refine_rounds: 24         # [1] local-sampling rounds (box shrinking 0.75 per round)
    refine_n_local: 128       # [1] samples per centre and round. Twice these two (256 / 64):
    converge_rounds: 40       # [1] rounds converging single designs   the towed front's
    converge_n_local: 32      # [1] samples per design and round       hypervolume -0.83 %
                              # (64 designs against 58), its job 620 s CPU against 376 s
                              # (benchmarks/out/polish_budget.txt); in air the main front is
                              # empty; the towed one spends 96 % of its CPU in separated-flow solves
    slsqp_max_iter: 20        # [1] SLSQP iterations per start and objective
  robustness:                 # the main front under the Monte-Carlo study's uncertainty
    study: monte_carlo        # whose `parameters` are drawn (relative: times the design's value)
    n_samples: 1024           # [1] draws per design (common to every design)
    design: sobol
    conf_level: 0.95          # [1] level of the P(net lift > 0 and thrust >= 0) interval
    interval: wilson          # wilson | clopper_pearson
  lowest_voltage:             # per geometry of a grid over the box (clamp length at its minimum)
    n_length: 5               # [1] 5 x 4 x 4 = 80 geometries (plus the species' own)
    n_width: 4                # [1]
    n_thickness: 4            # [1]
    n_voltage: 66             # [1] 0.1 V steps over 0.5-7 V (a 0.5 V grid misses windows of
                              # feasibility narrower than a step), then bisection
    n_pitch: 16               # [1] 1 deg steps: an 8 x 10 pitch x speed grid moved
    n_speed: 19               # [1] 0.5 m/s   the lowest voltage by up to 1 V
    n_bisect: 12              # [1] bracket / 2^12: ~2.4e-5 V
  species: [aeshna_multicolor, anax_parthenope_julius, sympetrum_frequens]
  operating_point:            # the species' own (the seed's): 1 V, cruise pitch, speed of max lift
    voltage: 1.0              # [V]
    pitch: 6.5                # [deg]
    speed:                    # [m/s]
      aeshna_multicolor: 7.1
      anax_parthenope_julius: 5.1
      sympetrum_frequens: 4.0
  uvlm:                       # the self-propelled front's picks rechecked by the UVLM, one job
    enabled: true             # per pick (ipmc.physics.uvlm; ~5 s each with a warm numba cache,
                              # 20-60 s for the first with an empty one)
    n_chordwise: 3            # [1] panels: converged defaults, docs/model.md sec. 6.2
    n_spanwise: 8             # [1]
    steps_per_cycle: 32       # [1]
    n_cycles: 2               # [1]
  mf:                         # the multi-fidelity UVLM-level search (ipmc.stages.design_mf): a
                              # surrogate rho f_strip + beta + delta over the box (attached flow,
                              # strip-valid designs only), rounds of UVLM batches chosen by the
                              # expected improvement of net lift at fixed power levels times
                              # P(thrust >= 0), the verified front in front.nc and the held-out
                              # audit in mf_audit.nc
    enabled: true
    n_initial: 48             # [1] initial space-filling UVLM training runs
    n_holdout: 48             # [1] held-out space-filling UVLM runs: the audit only
    n_candidates: 16384       # [1] acquisition candidates (strip model: 2^14 in ~5 s)
    rounds: 3                 # [1] acquisition rounds
    batch_size: 8             # [1] UVLM runs per round, one per power level
    points_per_job: 16        # [1] UVLM runs per job (~4 s each at 3 x 6 panels, 24 steps;
                              # a job start with its PteraSoftware import ~3 s)
    seed: 20240614            # [1] initial; held-out seed + 1; candidates seed + 2
    calibrate: true           # intervals scaled by the training runs' leave-one-out quantile
    max_iterations: 10        # [1] alternations of GLS and the GP fit
    gp: {nu: 2.5, n_starts: 4, seed: 0, length_scale_bounds: [1.0e-2, 1.0e+3], constant_bounds: [1.0e-3, 1.0e+4], noise_bounds: [1.0e-8, 1.0e-1], variance_calibration: loo}
    uvlm:                     # the README's cheapest converged settings (lift 0.63 %, dT 1.8 %)
      n_chordwise: 3          # [1]
      n_spanwise: 6           # [1]
      steps_per_cycle: 24     # [1] (Richardson extrapolation with 12)
      n_cycles: 2             # [1]
      time_extrapolation: true
