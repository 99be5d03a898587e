$schema: "https://json-schema.org/draft/2020-12/schema"
title: IPMC flapping-wing study pipeline configuration
description: >
  Strict schema of config/config.yaml. Every object refuses unknown keys. Units: SI, except
  angles in degrees [deg]. Checks that JSON schema cannot express (min <= max, whole number of
  steps, Sobol sample counts, cross-references between keys) live in ipmc/study/config.py and run at
  parse time with this schema. A pipeline stage adds one top-level property here and its
  definitions under $defs (a section per stage, marked below). `x-domain: <name>` marks a
  number whose bounds are those of ipmc.study.domains.DOMAINS[<name>] (the one table of input
  ranges, shared with the `ipmc` command and the cubes' domain masks):
  tests/unit/test_domains.py fails with a diff when a bound here or its description disagrees.
  ipmc/study/config.py reads every `number` as a finite number (.nan and .inf are refused).
type: object
additionalProperties: false
required: [studies]
properties:
  model:
    $ref: "#/$defs/model"
    default: {}
  execution:
    $ref: "#/$defs/execution"
    default: {}
  studies:
    $ref: "#/$defs/studies"
  sensitivity:
    $ref: "#/$defs/sensitivity"
    default: {}
  uncertainty:
    $ref: "#/$defs/uncertainty"
    default: {}
  calibration:
    $ref: "#/$defs/calibration"
    default: {}
  surrogates:
    $ref: "#/$defs/surrogates"
    default: {}
  design:
    $ref: "#/$defs/design"
    default: {}
  fidelity:
    $ref: "#/$defs/fidelity"
    default: {}

$defs:
  # ------------------------------------------------------------------------------------------
  # shared: the nominal model and execution knobs
  # ------------------------------------------------------------------------------------------
  model:
    type: object
    additionalProperties: false
    description: nominal physics shared by every study (docs/model.md)
    properties:
      n_modes:
        type: integer
        x-domain: n_modes
        minimum: 4
        maximum: 50
        default: 6
        description: number of assumed clamped-free modes [1], in [4, 50] (model.md sec. 1 asks for >= 4)
      n_phase:
        type: integer
        x-domain: n_phase
        minimum: 16
        maximum: 3600
        default: 180
        description: phases per flapping cycle for the cycle means [1], in [16, 3600] (ipmc.physics.wing.performance needs >= 16)
      n_strips:
        type: integer
        x-domain: n_strips
        minimum: 1
        maximum: 500
        default: 20
        description: span strips of the `strip` method [1], in [1, 500]
      coupling:
        type: string
        enum: [aeroelastic, none]
        default: aeroelastic
        description: "the wing's motion: aeroelastic (two-way, the beam carries the strip loads, docs/model.md sec. 3.8) or none (in vacuo, the seed's one-way procedure)"
      balance:
        $ref: "#/$defs/balance"
        default: {}
      material:
        $ref: "#/$defs/material"
        default: {}
      aero:
        $ref: "#/$defs/aero"
        default: {}

  balance:
    type: object
    additionalProperties: false
    description: the coupled solve's harmonic balance (ipmc.physics.aeroelastic.BalanceSettings, docs/model.md sec. 3.8.3)
    properties:
      n_stations:
        type: integer
        minimum: 1
        maximum: 64
        default: 8
        description: Gauss-Legendre stations of the nonlinear remainder's projection [1], in [1, 64]
      n_phase:
        type: integer
        x-domain: n_phase
        minimum: 16
        maximum: 3600
        default: 16
        description: equally spaced phases of the first harmonic at attached stations [1], in [16, 3600]
      n_arc:
        type: integer
        minimum: 2
        maximum: 64
        default: 8
        description: Gauss phases on each arc between the stall crossings at separating stations [1], in [2, 64]
      tolerance:
        type: number
        minimum: 1.0e-15
        maximum: 1.0e-2
        default: 1.0e-10
        description: relative change of the modal coordinates at which a point has converged [1], in [1e-15, 1e-2]
      max_iterations:
        type: integer
        minimum: 1
        maximum: 1000
        default: 60
        description: iterations after which a point that has not converged is masked (invalid_reason coupling_not_converged) [1], in [1, 1000]
  material:
    type: object
    additionalProperties: false
    description: nominal IPMC material (ipmc.physics.material.IPMC)
    properties:
      density:
        type: number
        x-domain: density
        exclusiveMinimum: 0
        maximum: 20000
        default: 2000.0
        description: IPMC mass density [kg/m^3], in (0, 20000]
      youngs_modulus:
        type: number
        x-domain: youngs_modulus
        exclusiveMinimum: 0
        maximum: 1.0e+12
        default: 4.546e+8
        description: storage (Young's) modulus [Pa], in (0, 1e12]
      loss_factor:
        type: number
        x-domain: loss_factor
        minimum: 0
        maximum: 10
        default: 0.045
        description: hysteretic loss factor [1], in [0, 10]
      strain_scale:
        type: number
        x-domain: strain_scale
        exclusiveMinimum: 0
        maximum: 1
        default: 1.0e-5
        description: scale k_d of the seed's strain coefficient [1], in (0, 1]
      permittivity:
        type: number
        x-domain: permittivity
        exclusiveMinimum: 0
        maximum: 1000
        default: 3.0e-2
        description: dielectric permittivity [F/m], in (0, 1000]

  aero:
    type: object
    additionalProperties: false
    description: nominal aerodynamic parameters (ipmc.physics.aero.AeroParams), angles in degrees
    properties:
      air_density:
        type: number
        x-domain: air_density
        exclusiveMinimum: 0
        maximum: 100
        default: 1.225
        description: air density [kg/m^3], in (0, 100]
      zero_lift_angle:
        type: number
        x-domain: zero_lift_angle
        minimum: -30
        maximum: 30
        default: 0.0
        description: zero-lift angle alpha0 [deg], in [-30, 30]
      suction_efficiency:
        type: number
        x-domain: suction_efficiency
        minimum: 0
        maximum: 1
        default: 0.98
        description: leading-edge suction efficiency eta_s [1], in [0, 1]
      friction:
        anyOf:
          - const: laminar
          - type: number
            x-domain: friction
            minimum: 0
            maximum: 1
            description: constant skin-friction drag coefficient [1], in [0, 1]
        default: laminar
        description: skin-friction drag coefficient [1] - the string 'laminar' (Blasius flat plate) or a constant in [0, 1]
      kinematic_viscosity:
        type: number
        x-domain: kinematic_viscosity
        exclusiveMinimum: 0
        maximum: 1.0e-2
        default: 1.5e-5
        description: kinematic viscosity of air [m^2/s], in (0, 1e-2]
      moment_coefficient:
        type: number
        x-domain: moment_coefficient
        minimum: -1
        maximum: 1
        default: 0.0
        description: section moment coefficient about the aerodynamic centre Cmac [1], in [-1, 1]
      stall_angle_max:
        type: [number, "null"]
        x-domain: stall_angle_max
        minimum: -90
        maximum: 90
        default: 13.0
        description: upper stall angle of alpha_LE [deg], in [-90, 90]; null switches upper stall off
      stall_angle_min:
        type: [number, "null"]
        x-domain: stall_angle_min
        minimum: -90
        maximum: 90
        default: null
        description: lower stall angle of alpha_LE [deg], in [-90, 90]; null (default) switches lower stall off
      crossflow_drag:
        type: number
        x-domain: crossflow_drag
        minimum: 0
        maximum: 10
        default: 1.98
        description: cross-flow drag coefficient of the separated plate [1], in [0, 10]
      exact_theodorsen:
        type: boolean
        default: false
        description: true for the exact Theodorsen function, false for Scherer's rational form
      finite_span:
        type: boolean
        default: true
        description: apply Jones' finite-span factor and the downwash (false - 2-D section)

  execution:
    type: object
    additionalProperties: false
    description: knobs that change how jobs run, never what they compute (not part of config_sha256)
    properties:
      debug_delay_s:
        type: number
        minimum: 0
        maximum: 60
        default: 0.0
        description: >
          TEST AID ONLY [s], in [0, 60] - every chunk job sleeps this long before solving so
          that tests/workflow/test_resume.py can kill a run in the middle of the fan-out. Keep 0.
      max_points:
        type: integer
        minimum: 1
        maximum: 1000000000000
        default: 10000000
        description: >
          most design points one study may have [1] (disk ~170 bytes per point for shards and
          cube, uncompressed); a study above it is refused before any job starts, with its
          estimate of points, jobs, run time and disk (ipmc.study.cost)
      max_core_hours:
        type: number
        exclusiveMinimum: 0
        maximum: 1000000
        default: 24.0
        description: >
          most CPU time one study may take [h of one core], estimated from the measured cost
          per point of its kind and method (ipmc.study.cost.POINT_COST_S); a study above it is
          refused before any job starts, with the estimate

  # ------------------------------------------------------------------------------------------
  # axes: {values: [...]}, {min, max, step} or {min, max, num[, scale]}
  # ------------------------------------------------------------------------------------------
  axis:
    type: object
    additionalProperties: false
    minProperties: 1
    description: >
      an axis - either {values: [v1, v2, ...]} (strictly increasing), or {min, max, step}
      (linear, both ends included, max - min a whole number of steps), or {min, max, num} with
      optional scale linear (default) or log
    properties:
      values:
        type: array
        minItems: 1
        uniqueItems: true
        items:
          type: number
          description: a coordinate value [unit of the axis], finite
        description: explicit, strictly increasing coordinate values [unit of the axis]
      min:
        type: number
        description: first value of the axis [unit of the axis]
      max:
        type: number
        description: last value of the axis [unit of the axis], >= min
      step:
        type: number
        exclusiveMinimum: 0
        description: spacing of a linear axis [unit of the axis], > 0
      num:
        type: integer
        minimum: 1
        maximum: 100000
        description: number of values [1], 1 to 100000
      scale:
        enum: [linear, log]
        description: spacing of a {min, max, num} axis - linear (default) or log (geometric)

  voltage_axis:
    description: drive-voltage amplitude axis [V], values in (0, 7] (EMI-Tf ionic-liquid IPMCs work up to 7 V, seed sec. 1)
    allOf:
      - $ref: "#/$defs/axis"
      - properties:
          min: {x-domain: voltage, exclusiveMinimum: 0, maximum: 7, description: "first voltage [V], in (0, 7]"}
          max: {x-domain: voltage, exclusiveMinimum: 0, maximum: 7, description: "last voltage [V], in (0, 7]"}
          values:
            items: {x-domain: voltage, exclusiveMinimum: 0, maximum: 7, description: "voltage [V], in (0, 7]"}

  pitch_axis:
    description: pitch angle of the flapping axis [deg], values in [-45, 45]
    allOf:
      - $ref: "#/$defs/axis"
      - properties:
          min: {x-domain: pitch, minimum: -45, maximum: 45, description: "first pitch angle [deg], in [-45, 45]"}
          max: {x-domain: pitch, minimum: -45, maximum: 45, description: "last pitch angle [deg], in [-45, 45]"}
          values:
            items: {x-domain: pitch, minimum: -45, maximum: 45, description: "pitch angle [deg], in [-45, 45]"}

  speed_axis:
    description: flight-speed axis [m/s], values in (0, 100]
    allOf:
      - $ref: "#/$defs/axis"
      - properties:
          min: {x-domain: speed, exclusiveMinimum: 0, maximum: 100, description: "first speed [m/s], in (0, 100]"}
          max: {x-domain: speed, exclusiveMinimum: 0, maximum: 100, description: "last speed [m/s], in (0, 100]"}
          values:
            items: {x-domain: speed, exclusiveMinimum: 0, maximum: 100, description: "speed [m/s], in (0, 100]"}

  frequency_axis:
    description: drive-frequency axis [Hz], values in (0, 1000]
    allOf:
      - $ref: "#/$defs/axis"
      - properties:
          min: {x-domain: frequency, exclusiveMinimum: 0, maximum: 1000, description: "first frequency [Hz], in (0, 1000]"}
          max: {x-domain: frequency, exclusiveMinimum: 0, maximum: 1000, description: "last frequency [Hz], in (0, 1000]"}
          values:
            items: {x-domain: frequency, exclusiveMinimum: 0, maximum: 1000, description: "frequency [Hz], in (0, 1000]"}

  factor_axis:
    description: multiplier on a nominal value [1], values in (0, 100]
    allOf:
      - $ref: "#/$defs/axis"
      - properties:
          min: {exclusiveMinimum: 0, maximum: 100, description: "first factor [1], in (0, 100]"}
          max: {exclusiveMinimum: 0, maximum: 100, description: "last factor [1], in (0, 100]"}
          values:
            items: {exclusiveMinimum: 0, maximum: 100, description: "factor [1], in (0, 100]"}

  # ------------------------------------------------------------------------------------------
  # stage `studies` (issue 5): named studies -> results/cubes/{name}.nc
  # ------------------------------------------------------------------------------------------
  studies:
    type: object
    minProperties: 1
    description: named studies; a name (lower case, digits, '_') is the cube's file name results/cubes/{name}.nc
    propertyNames:
      pattern: "^[a-z][a-z0-9_]{0,63}$"
      description: study name - lower-case letter, then lower-case letters, digits or '_' (at most 64)
    additionalProperties:
      $ref: "#/$defs/study"

  study:
    type: object
    required: [kind]
    description: a study; its `kind` selects the keys it takes (each kind's schema below is strict)
    properties:
      kind:
        enum: [frequency_response, operating_grid, material_sweeps, monte_carlo]
        description: what the study computes (one of frequency_response, operating_grid, material_sweeps, monte_carlo)
    allOf:
      - if: {properties: {kind: {const: frequency_response}}, required: [kind]}
        then: {$ref: "#/$defs/frequency_response"}
      - if: {properties: {kind: {const: operating_grid}}, required: [kind]}
        then: {$ref: "#/$defs/operating_grid"}
      - if: {properties: {kind: {const: material_sweeps}}, required: [kind]}
        then: {$ref: "#/$defs/material_sweeps"}
      - if: {properties: {kind: {const: monte_carlo}}, required: [kind]}
        then: {$ref: "#/$defs/monte_carlo"}

  enabled:
    type: boolean
    default: true
    description: run this study (true) or skip it (false)

  species_list:
    type: array
    minItems: 1
    uniqueItems: true
    items:
      enum: [aeshna_multicolor, anax_parthenope_julius, sympetrum_frequens, validation_beam]
      description: a wing of ipmc.seed.SPECIES
    description: wings to study (ipmc.seed.SPECIES), no repeats

  method_list:
    type: array
    minItems: 1
    uniqueItems: true
    items:
      enum: [section75, strip]
      description: section75 (the seed's 3/4-span section) or strip (elastic shape over strips)
    description: aerodynamic integration methods, no repeats

  chunk_size:
    type: integer
    minimum: 1
    maximum: 10000000
    description: design points per chunk job [1], 1 to 1e7; pick it so a job takes seconds to a minute

  voltage:
    type: number
    x-domain: voltage
    exclusiveMinimum: 0
    maximum: 7
    description: drive-voltage amplitude [V], in (0, 7] (EMI-Tf IPMC limit, seed sec. 1)

  pitch:
    type: number
    x-domain: pitch
    minimum: -45
    maximum: 45
    description: pitch angle of the flapping axis [deg], in [-45, 45]

  parameter_name:
    enum:
      - density
      - youngs_modulus
      - loss_factor
      - strain_scale
      - permittivity
      - length
      - width
      - thickness
      - clamp_length
      - suction_efficiency
      - crossflow_drag
      - air_density
      - kinematic_viscosity
    description: a model input that studies may vary (ipmc.study.experiments.PARAMETERS)

  frequency_response:
    type: object
    additionalProperties: false
    description: tip response vs drive frequency (the seed's Figs 4 and 8)
    properties:
      kind: {const: frequency_response}
      enabled: {$ref: "#/$defs/enabled", default: true}
      species:
        $ref: "#/$defs/species_list"
        default: [aeshna_multicolor, anax_parthenope_julius, sympetrum_frequens, validation_beam]
      voltage:
        $ref: "#/$defs/voltage"
        default: 1.0
      frequency:
        $ref: "#/$defs/frequency_axis"
        default: {min: 0.5, max: 40.0, step: 0.025}
      chunk_size:
        $ref: "#/$defs/chunk_size"
        default: 20000

  operating_grid:
    type: object
    additionalProperties: false
    description: every performance output on a species x method x voltage x pitch x speed grid
    properties:
      kind: {const: operating_grid}
      enabled: {$ref: "#/$defs/enabled", default: true}
      species:
        $ref: "#/$defs/species_list"
        default: [aeshna_multicolor, anax_parthenope_julius, sympetrum_frequens]
      method:
        $ref: "#/$defs/method_list"
        default: [section75, strip]
      voltage:
        $ref: "#/$defs/voltage_axis"
        default: {min: 0.5, max: 7.0, step: 0.5}
      pitch:
        $ref: "#/$defs/pitch_axis"
        default: {min: 0.0, max: 15.0, step: 0.25}
      speed:
        $ref: "#/$defs/speed_axis"
        default: {min: 1.0, max: 10.0, step: 0.1}
      chunk_size:
        $ref: "#/$defs/chunk_size"
        default: 20000

  material_sweeps:
    type: object
    additionalProperties: false
    required: [parameters]
    description: one-at-a-time and two-way sweeps of material and geometry about each species' nominal design
    properties:
      kind: {const: material_sweeps}
      enabled: {$ref: "#/$defs/enabled", default: true}
      species:
        $ref: "#/$defs/species_list"
        default: [aeshna_multicolor, anax_parthenope_julius, sympetrum_frequens]
      method:
        $ref: "#/$defs/method_list"
        default: [section75, strip]
      voltage:
        $ref: "#/$defs/voltage"
        default: 1.0
      pitch:
        $ref: "#/$defs/pitch"
        default: 6.5
      speed:
        type: object
        description: flight speed per species [m/s], each in (0, 100]; every studied species needs one
        propertyNames:
          enum: [aeshna_multicolor, anax_parthenope_julius, sympetrum_frequens, validation_beam]
          description: a wing of ipmc.seed.SPECIES
        additionalProperties:
          type: number
          x-domain: speed
          exclusiveMinimum: 0
          maximum: 100
          description: flight speed [m/s], in (0, 100]
        default: {aeshna_multicolor: 7.1, anax_parthenope_julius: 5.1, sympetrum_frequens: 4.0}
      parameters:
        type: object
        minProperties: 1
        description: swept parameters, name -> {factor - axis of multipliers on the nominal} or {value - axis of values [SI]}
        propertyNames: {$ref: "#/$defs/parameter_name"}
        additionalProperties: {$ref: "#/$defs/sweep_setting"}
      one_at_a_time:
        type: array
        uniqueItems: true
        items: {$ref: "#/$defs/parameter_name"}
        description: parameters swept one at a time (others nominal); default - every key of `parameters`
      two_way:
        type: array
        default: []
        description: pairs [a, b] of parameters swept on a full two-way grid (a varies slowest)
        items:
          type: array
          minItems: 2
          maxItems: 2
          items: {$ref: "#/$defs/parameter_name"}
          description: a pair [a, b] of distinct keys of `parameters`
      chunk_size:
        $ref: "#/$defs/chunk_size"
        default: 5000

  sweep_setting:
    type: object
    additionalProperties: false
    minProperties: 1
    maxProperties: 1
    description: exactly one of {factor - multipliers on the nominal [1]} or {value - absolute values in the parameter's SI unit}
    properties:
      factor: {$ref: "#/$defs/factor_axis"}
      value: {$ref: "#/$defs/axis"}

  monte_carlo:
    type: object
    additionalProperties: false
    required: [parameters]
    description: uncertain inputs sampled N times, each sample evaluated at every operating condition
    properties:
      kind: {const: monte_carlo}
      enabled: {$ref: "#/$defs/enabled", default: true}
      species:
        $ref: "#/$defs/species_list"
        default: [aeshna_multicolor, anax_parthenope_julius, sympetrum_frequens]
      method:
        $ref: "#/$defs/method_list"
        default: [section75]
      n_samples:
        type: integer
        minimum: 2
        maximum: 1048576
        default: 4096
        description: number of samples N [1], 2 to 2^20 (a power of two for design sobol)
      design:
        enum: [random, lhs, sobol]
        default: sobol
        description: sampling design - random (numpy PCG64), lhs (Latin hypercube) or sobol (scrambled), scipy.stats.qmc
      seed:
        type: integer
        minimum: 0
        maximum: 4294967295
        default: 20240611
        description: seed of the design's random generator [1], 0 to 2^32 - 1 (recorded in the cube)
      voltage:
        $ref: "#/$defs/voltage_axis"
        default: {values: [1.0, 3.0, 5.0, 7.0]}
      pitch:
        $ref: "#/$defs/pitch_axis"
        default: {values: [6.5]}
      speed:
        $ref: "#/$defs/speed_axis"
        default: {values: [2.0, 4.0, 6.0, 8.0]}
      parameters:
        type: object
        minProperties: 1
        description: uncertain inputs, name -> distribution (independent marginals)
        propertyNames: {$ref: "#/$defs/parameter_name"}
        additionalProperties: {$ref: "#/$defs/distribution"}
      chunk_size:
        $ref: "#/$defs/chunk_size"
        default: 50000

  distribution:
    type: object
    additionalProperties: false
    required: [distribution]
    description: >
      a marginal distribution - normal and lognormal take mean and cov; uniform takes lower
      and upper; truncnorm takes mean, cov (of the parent normal), lower and upper
    properties:
      distribution:
        enum: [normal, lognormal, uniform, truncnorm]
        description: family of the marginal (normal, lognormal, uniform, truncnorm)
      mean:
        type: number
        description: mean (of the parent normal for truncnorm) [the parameter's unit, or 1 if relative]
      cov:
        type: number
        exclusiveMinimum: 0
        maximum: 10
        description: coefficient of variation std/|mean| [1], in (0, 10]
      lower:
        type: number
        description: lower bound (uniform, truncnorm) [the parameter's unit, or 1 if relative], < upper
      upper:
        type: number
        description: upper bound (uniform, truncnorm) [the parameter's unit, or 1 if relative], > lower
      relative:
        type: boolean
        default: true
        description: true - the draw multiplies the nominal value (mean, lower, upper in [1]); false - the draw is the value itself (SI unit)

  # ------------------------------------------------------------------------------------------
  # stages `sensitivity` and `uncertainty` (issue 7): workflow/rules/sensitivity.smk
  # ------------------------------------------------------------------------------------------
  power_of_two:
    type: integer
    enum: [2, 4, 8, 16, 32, 64, 128, 256, 512, 1024, 2048, 4096, 8192, 16384, 32768, 65536, 131072, 262144]
    description: a power of two [1], 2 to 2^18 (Sobol' sequence balance)

  performance_output:
    enum: [frequency, flapping_angle, tip_deflection, lift, thrust, power, efficiency, wing_mass, net_lift_pair, attached_fraction]
    description: an output of ipmc.physics.wing.performance (a cube variable of the performance studies)

  # the Gaussian process of a surrogate (ipmc.analysis.surrogate.fit): stages surrogate and sensitivity
  gp:
    type: object
    additionalProperties: false
    description: the Gaussian process (ipmc.analysis.surrogate.fit)
    properties:
      nu: {enum: [0.5, 1.5, 2.5], default: 2.5, description: "Matern smoothness [1] (2.5: twice differentiable)"}
      n_starts: {type: integer, minimum: 1, maximum: 51, default: 4, description: "starts of the hyperparameter optimiser [1], the initial guess (the previous fit in a refit) included, the rest random"}
      seed: {type: integer, minimum: 0, maximum: 4294967295, default: 0, description: "seed of the random optimiser starts [1] (a refit to n training points uses seed + n)"}
      length_scale_bounds: {type: array, minItems: 2, maxItems: 2, items: {type: number, exclusiveMinimum: 0}, default: [1.0e-2, 1.0e+3], description: "bounds of the length scales [1], fractions of each input's range"}
      constant_bounds: {type: array, minItems: 2, maxItems: 2, items: {type: number, exclusiveMinimum: 0}, default: [1.0e-3, 1.0e+4], description: "bounds of the signal variance [1], normalised target squared"}
      noise_bounds: {type: array, minItems: 2, maxItems: 2, items: {type: number, exclusiveMinimum: 0}, default: [1.0e-8, 1.0e-1], description: "bounds of the white-noise variance [1], normalised target squared"}
      variance_calibration: {enum: [loo, ml], default: loo, description: "loo - rescale the variances by leave-one-out residuals (calibrated intervals); ml - plain maximum likelihood"}

  sensitivity:
    type: object
    additionalProperties: false
    description: Sobol indices (solver and surrogate), Morris screening and total-index maps per species
    properties:
      enabled: {$ref: "#/$defs/enabled", default: true}
      study:
        type: string
        default: monte_carlo
        description: the monte_carlo study whose input distributions (and nominal model) define the inputs
      species:
        $ref: "#/$defs/species_list"
        default: [aeshna_multicolor, anax_parthenope_julius, sympetrum_frequens]
      method:
        enum: [section75, strip]
        default: section75
        description: aerodynamic span integration of the solver runs (section75 is the seed's)
      targets:
        type: array
        minItems: 1
        uniqueItems: true
        items: {$ref: "#/$defs/performance_output"}
        default: [net_lift_pair, lift, thrust]
        description: outputs analysed; the first is the maps' headline target
      operating_point:
        type: object
        additionalProperties: false
        description: where the Sobol and Morris indices are computed
        properties:
          voltage: {type: number, x-domain: voltage, exclusiveMinimum: 0, maximum: 7, default: 1.0, description: "drive amplitude [V], in (0, 7]"}
          pitch: {type: number, x-domain: pitch, minimum: -45, maximum: 45, default: 6.5, description: "pitch of the flapping axis [deg], in [-45, 45]"}
          speed:
            type: object
            minProperties: 1
            description: flight speed per species [m/s], in (0, 100]; every analysed species needs one
            propertyNames: {enum: [aeshna_multicolor, anax_parthenope_julius, sympetrum_frequens, validation_beam]}
            additionalProperties: {type: number, x-domain: speed, exclusiveMinimum: 0, maximum: 100, description: "flight speed [m/s], in (0, 100]"}
            default: {aeshna_multicolor: 7.1, anax_parthenope_julius: 5.1, sympetrum_frequens: 4.0}
        default: {}
      sobol:
        type: object
        additionalProperties: false
        description: Saltelli/Sobol sampling and analysis (SALib)
        properties:
          n_base: {$ref: "#/$defs/power_of_two", default: 4096, description: "base samples N on the solver [1], power of two: N (D + 2) solver runs per species"}
          n_base_surrogate: {$ref: "#/$defs/power_of_two", default: 4096, description: "base samples N of the surrogate's posterior analysis [1], power of two: N (D + 2) points per realization"}
          n_bootstrap: {type: integer, minimum: 10, maximum: 10000, default: 100, description: "bootstrap resamples of the confidence intervals [1], 10 to 10000"}
          conf_level: {type: number, minimum: 0.5, maximum: 0.999, default: 0.95, description: "confidence level of the intervals [1], in [0.5, 0.999]"}
          seed: {type: integer, minimum: 0, maximum: 4294967295, default: 7, description: "seed of the scrambled Sobol sequence [1] (bootstrap: seed + 1)"}
          nonfinite:
            enum: ["nan", drop_blocks]
            default: "nan"
            description: failed points - nan (the target's indices are NaN, with a count) or drop_blocks (drop whole Saltelli blocks, conditional indices)
        default: {}
      morris:
        type: object
        additionalProperties: false
        description: Morris elementary-effects screening (SALib), unit cube
        properties:
          n_trajectories: {type: integer, minimum: 2, maximum: 100000, default: 100, description: "trajectories r [1]: r (D + 1) solver runs"}
          num_levels: {type: integer, minimum: 2, maximum: 12, enum: [2, 4, 6, 8, 10, 12], default: 4, description: "grid levels p [1], even, 2 to 12"}
        default: {}
      maps:
        type: object
        additionalProperties: false
        description: total Sobol indices at every (voltage, speed) point (one sample broadcast over the grid)
        properties:
          n_base: {$ref: "#/$defs/power_of_two", default: 1024, description: "base samples N at every grid point [1], power of two"}
          voltage: {$ref: "#/$defs/voltage_axis", default: {values: [1.0, 3.0, 5.0, 7.0]}}
          speed: {$ref: "#/$defs/speed_axis", default: {values: [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0]}}
          chunk_size: {type: integer, minimum: 1, maximum: 10000000, default: 16384, description: "Saltelli rows per solver call [1] (memory bound: rows x grid points)"}
        default: {}
      surrogate:
        type: boolean
        default: true
        description: also analyse a surrogate (global from the surrogate stage and/or local, per surrogate_source), gate it by Q^2 and compare it with the solver
      surrogate_source:
        enum: [auto, global, local]
        default: auto
        description: which surrogate's indices are computed - global (the surrogate stage's, over voltage and speed too), local (fitted here on the analysis's own input space at the operating point) or auto (the one of larger Q^2 on the check points)
      surrogate_gate:
        type: object
        additionalProperties: false
        description: accuracy of the surrogate on the analysis's own distribution (fresh solver points at the operating point, uncertain inputs i.i.d. from their marginals)
        properties:
          q2_min: {type: number, minimum: 0, maximum: 1, default: 0.9, description: "smallest Q^2 [1], in [0, 1], at which the surrogate's indices are used; below it they are shown as not usable"}
          n_check: {type: integer, minimum: 8, maximum: 100000, default: 256, description: "check points run through the solver [1], 8 to 100000"}
          seed: {type: integer, minimum: 0, maximum: 4294967295, default: 3, description: "seed of the check points [1]"}
        default: {}
      posterior:
        type: object
        additionalProperties: false
        description: posterior realizations of the surrogate on the Saltelli sample (ipmc.analysis.sensitivity.posterior_sobol); the bootstrap is sobol.n_bootstrap, the level sobol.conf_level
        properties:
          n_realizations: {type: integer, minimum: 2, maximum: 100000, default: 100, description: "joint realizations K of the GP posterior [1]"}
          seed: {type: integer, minimum: 0, maximum: 4294967295, default: 11, description: "seed of the realizations [1]"}
        default: {}
      local_surrogate:
        type: object
        additionalProperties: false
        description: the local GP over the uncertain inputs only, at the operating point (not used with surrogate_source global)
        properties:
          n_train: {type: integer, minimum: 8, maximum: 20000, default: 256, description: "training points run through the solver [1], 8 to 20000 (GP cost ~ n^3)"}
          design:
            enum: [lhs, sobol, random]
            default: lhs
            description: space-filling design in probability (ipmc.study.experiments.unit_design) - lhs, sobol (n_train a power of two) or random
          quantile:
            type: number
            exclusiveMinimum: 0
            maximum: 0.25
            default: 1.0e-6
            description: q [1], in (0, 0.25] - the design spans the [q, 1 - q] quantiles of each marginal, which are also the GP's box (Sobol points beyond it are clipped onto it)
          seed: {type: integer, minimum: 0, maximum: 4294967295, default: 5, description: "seed of the training design [1]"}
          gp:
            $ref: "#/$defs/gp"
            default: {}
        default: {}

  uncertainty:
    type: object
    additionalProperties: false
    description: statistics of a monte_carlo cube per species and operating point
    properties:
      enabled: {$ref: "#/$defs/enabled", default: true}
      study:
        type: string
        default: monte_carlo
        description: the monte_carlo study whose cube is summarised (runs when that study is enabled); must name a monte_carlo study unless enabled is false
      variables:
        type: array
        minItems: 1
        uniqueItems: true
        items: {$ref: "#/$defs/performance_output"}
        default: [frequency, tip_deflection, flapping_angle, lift, thrust, power, efficiency, net_lift_pair]
        description: cube variables summarised
      positive:
        type: array
        uniqueItems: true
        items: {$ref: "#/$defs/performance_output"}
        default: [net_lift_pair, thrust]
        description: variables whose probability of being > 0 is estimated, with an interval
      quantiles:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: number, minimum: 0, maximum: 1}
        default: [0.05, 0.5, 0.95]
        description: quantile levels [1], in [0, 1], distinct at percent resolution
      conf_level: {type: number, minimum: 0.5, maximum: 0.9999, default: 0.95, description: "level of the probability intervals [1]"}
      interval: {enum: [wilson, clopper_pearson], default: wilson, description: "binomial interval of P(> 0)"}
      cov_tol: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.01, description: "stopping rule: converged when se(mean) <= max(cov_tol |mean|, atol) [1]"}
      atol:
        type: object
        description: absolute floor of the stopping rule per variable [the variable's cube unit], >= 0; missing - 0
        propertyNames: {$ref: "#/$defs/performance_output"}
        additionalProperties: {type: number, minimum: 0}
        default: {net_lift_pair: 1.0e-4, thrust: 1.0e-5}

  # ------------------------------------------------------------------------------------------
  # stage `calibration` (issue 7): workflow/rules/calibration.smk
  # ------------------------------------------------------------------------------------------
  calibration:
    type: object
    additionalProperties: false
    description: fit of uncertain parameters to the seed's reported numbers (model.md sec. 5), per species and joint
    properties:
      enabled: {$ref: "#/$defs/enabled", default: true}
      species:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [aeshna_multicolor, anax_parthenope_julius, sympetrum_frequens]}
        default: [aeshna_multicolor, anax_parthenope_julius, sympetrum_frequens]
        description: species fitted (the seed reports numbers for these three)
      parameters:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [youngs_modulus, loss_factor, strain_scale, clamp_length, suction_efficiency, zero_lift_angle]}
        default: [youngs_modulus, loss_factor, strain_scale, clamp_length]
        description: fitted parameters (ipmc.analysis.calibration.DEFAULT_PARAMETERS, OPTIONAL_PARAMETERS)
      bounds:
        type: object
        description: bound overrides, name -> [lower, upper] [SI; deg for zero_lift_angle]; only fitted parameters
        propertyNames: {enum: [youngs_modulus, loss_factor, strain_scale, clamp_length, suction_efficiency, zero_lift_angle]}
        additionalProperties: {type: array, minItems: 2, maxItems: 2, items: {type: number}}
        default: {}
      weights:
        type: object
        description: target weights >= 0 over the defaults (1 for wing_mass, tip_deflection, frequency, flapping_angle; 0 - reported, not fitted - for the aerodynamic targets)
        propertyNames: {enum: [wing_mass, tip_deflection, frequency, flapping_angle, pitch_of_max_lift, max_lift, speed_of_max_lift, thrust_at_max_lift, net_lift_pair]}
        additionalProperties: {type: number, minimum: 0}
        default: {}
      per_species_in_joint:
        type: array
        uniqueItems: true
        items: {enum: [youngs_modulus, loss_factor, strain_scale, clamp_length, suction_efficiency, zero_lift_angle]}
        default: []
        description: parameters given one value per species in the joint fit (all others shared - one material)
      n_starts: {type: integer, minimum: 1, maximum: 200, default: 8, description: "Latin-hypercube starts of the optimizer [1] (plus the defaults)"}
      seed: {type: integer, minimum: 0, maximum: 4294967295, default: 0, description: "seed of the starts [1]"}
      max_nfev: {type: integer, minimum: 1, maximum: 100000, default: 200, description: "evaluation budget per start [1]"}
      method:
        enum: [section75, strip]
        default: section75
        description: aerodynamic span integration of the seed procedure (section75 is the seed's)

  # ------------------------------------------------------------------------------------------
  # stage `surrogate` (issue 6): workflow/rules/surrogate.smk
  # ------------------------------------------------------------------------------------------
  log_target:
    enum: [auto, true, false]
    description: model the target in log space - true, false (linear; for targets that can be <= 0), or auto (log when every training value is > 0)

  surrogate_range:
    type: object
    additionalProperties: false
    required: [min, max]
    description: range of a surrogate input {min, max} [unit of the input], min < max (checked when the designs are built)
    properties:
      min: {type: number, description: "lower edge of the input's design box [unit of the input]"}
      max: {type: number, description: "upper edge of the input's design box [unit of the input], > min"}

  surrogates:
    type: object
    additionalProperties: false
    description: Gaussian-process surrogates per species and target over the Monte-Carlo study's uncertain inputs plus voltage and speed (and pitch)
    properties:
      enabled: {$ref: "#/$defs/enabled", default: true}
      study:
        type: string
        default: monte_carlo
        description: the monte_carlo study supplying the uncertain inputs (their distributions), the species and the nominal model
      species:
        oneOf:
          - type: "null"
          - $ref: "#/$defs/species_list"
        default: null
        description: wings to model (ipmc.seed.SPECIES); null - the study's species
      method:
        enum: [section75, strip]
        default: section75
        description: aerodynamic span integration of the solver runs (section75 is the seed's)
      targets:
        type: object
        minProperties: 1
        additionalProperties: false
        description: modelled outputs, name -> log_target (auto, true, false); an output left out is not modelled
        properties:
          lift: {$ref: "#/$defs/log_target", description: "cycle-mean lift of one wing [N]"}
          thrust: {$ref: "#/$defs/log_target", description: "cycle-mean thrust of one wing [N] (can be < 0)"}
          net_lift_pair: {$ref: "#/$defs/log_target", description: "net lift of a pair of wings [N] (can be < 0)"}
          power: {$ref: "#/$defs/log_target", description: "cycle-mean aerodynamic input power of one wing [W]"}
          frequency: {$ref: "#/$defs/log_target", description: "flapping (first-resonance) frequency [Hz]"}
          flapping_angle: {$ref: "#/$defs/log_target", description: "flapping angle [deg]"}
          tip_deflection: {$ref: "#/$defs/log_target", description: "tip deflection amplitude [m]"}
        default: {lift: auto, thrust: false, net_lift_pair: false, power: auto, frequency: auto, flapping_angle: auto, tip_deflection: auto}
      inputs:
        type: object
        additionalProperties: false
        description: the design box of the surrogates' inputs
        properties:
          quantile:
            type: number
            exclusiveMinimum: 0
            maximum: 0.25
            default: 1.0e-3
            description: q [1], in (0, 0.25] - the box of each uncertain input is its marginal's [q, 1 - q] quantiles (the design is space-filling in probability)
          voltage:
            allOf:
              - $ref: "#/$defs/surrogate_range"
              - properties:
                  min: {x-domain: voltage, exclusiveMinimum: 0, maximum: 7, description: "lowest voltage [V], in (0, 7]"}
                  max: {x-domain: voltage, exclusiveMinimum: 0, maximum: 7, description: "highest voltage [V], in (0, 7]"}
            default: {min: 1.0, max: 7.0}
            description: drive-voltage range [V], in (0, 7]
          speed:
            allOf:
              - $ref: "#/$defs/surrogate_range"
              - properties:
                  min: {x-domain: speed, exclusiveMinimum: 0, maximum: 100, description: "lowest speed [m/s], in (0, 100]"}
                  max: {x-domain: speed, exclusiveMinimum: 0, maximum: 100, description: "highest speed [m/s], in (0, 100]"}
            default: {min: 2.0, max: 8.0}
            description: flight-speed range [m/s], in (0, 100]
          pitch:
            oneOf:
              - type: "null"
              - allOf:
                  - $ref: "#/$defs/surrogate_range"
                  - properties:
                      min: {x-domain: pitch, minimum: -45, maximum: 45, description: "lowest pitch [deg], in [-45, 45]"}
                      max: {x-domain: pitch, minimum: -45, maximum: 45, description: "highest pitch [deg], in [-45, 45]"}
            default: null
            description: pitch range [deg], in [-45, 45], to make pitch an input; null - the study's pitch (fixed if it has one value, else an input over its range)
        default: {}
      design:
        type: object
        additionalProperties: false
        description: the space-filling designs (scipy.stats.qmc via ipmc.study.experiments.unit_design); training seed, test seed + 1, candidates seed + 2
        properties:
          kind:
            enum: [lhs, sobol, random]
            default: lhs
            description: lhs (Latin hypercube), sobol (scrambled; every size a power of two) or random
          n_train: {type: integer, minimum: 8, maximum: 20000, default: 512, description: "training points run through the solver [1], 8 to 20000 (GP cost ~ n^3)"}
          n_test: {type: integer, minimum: 4, maximum: 100000, default: 256, description: "held-out test points run through the solver [1], 4 to 100000"}
          n_candidates: {type: integer, minimum: 1, maximum: 1000000, default: 4096, description: "candidate pool of the refinement [1] (only the picked ones are solved), >= rounds x batch_size"}
          seed: {type: integer, minimum: 0, maximum: 4294967293, default: 20240612, description: "seed of the training design [1] (test: seed + 1, candidates: seed + 2)"}
        default: {}
      refine:
        type: object
        additionalProperties: false
        description: active refinement - per round, the batch of candidates of largest predictive std (conditioned on the batch so far) is solved and the GP refitted
        properties:
          rounds: {type: integer, minimum: 0, maximum: 20, default: 2, description: "refinement rounds [1], 0 to 20"}
          batch_size: {type: integer, minimum: 1, maximum: 10000, default: 32, description: "points added per round [1]"}
        default: {}
      gp:
        $ref: "#/$defs/gp"
        default: {}

  # ------------------------------------------------------------------------------------------
  # stage `design` (beyond the three species): workflow/rules/design.smk
  # ------------------------------------------------------------------------------------------
  design_range:
    type: object
    additionalProperties: false
    required: [min, max]
    description: bounds {min, max} of a design variable [unit of the variable], min <= max (min == max fixes it)
    properties:
      min: {type: number, description: "lower bound [unit of the variable]"}
      max: {type: number, description: "upper bound [unit of the variable], >= min"}

  design_objective:
    type: object
    additionalProperties: false
    required: [output, sense]
    description: an objective {output, sense} of the design search
    properties:
      output:
        enum: [net_lift_pair, power_pair, lift, thrust, power, frequency, tip_deflection, attached_fraction, wing_mass, aspect_ratio]
        description: an output of ipmc.analysis.design_search.space.evaluate (not an angle)
      sense:
        enum: [max, min]
        description: maximise (max) or minimise (min) it

  design:
    type: object
    additionalProperties: false
    description: >
      design search beyond the three species - over a box of wing geometries and operating
      points (nominal material of `model`), the most net lift for the least power, fronts,
      polishing, robustness, lowest voltages and picked designs (ipmc.stages.design_search)
    properties:
      enabled: {$ref: "#/$defs/enabled", default: true}
      method:
        enum: [section75, strip]
        default: section75
        description: aerodynamic span integration of every solver run (section75 is the seed's)
      structure:
        enum: [linear, large_amplitude]
        default: large_amplitude
        description: "structural model of the points: `linear` (the linear beam in air everywhere) or `large_amplitude` (points whose linear flapping angle exceeds the small-slope threshold, where the linear beam is 1 % off the Cosserat rod, are re-evaluated by the in-air fast large-amplitude model, ipmc.physics.nonlinear_air; beyond the fast model's measured reach, ipmc/data/validity_limit.json summary.fast_limit_deg, a point is on no front); large_amplitude needs method section75"
      bounds:
        type: object
        additionalProperties: false
        description: the design box, variable -> {min, max} [m, V, deg, m/s]; min == max fixes a variable
        properties:
          length:
            allOf:
              - $ref: "#/$defs/design_range"
              - properties:
                  min: {x-domain: length, exclusiveMinimum: 0, description: "shortest free wing length [m], in (0, inf)"}
                  max: {x-domain: length, exclusiveMinimum: 0, description: "longest free wing length [m], in (0, inf)"}
            default: {min: 0.02, max: 0.08}
            description: free wing length L_f [m]
          width:
            allOf:
              - $ref: "#/$defs/design_range"
              - properties:
                  min: {x-domain: width, exclusiveMinimum: 0, description: "narrowest wing width [m], in (0, inf)"}
                  max: {x-domain: width, exclusiveMinimum: 0, description: "widest wing width [m], in (0, inf)"}
            default: {min: 0.003, max: 0.015}
            description: wing width (chord) b [m]
          thickness:
            allOf:
              - $ref: "#/$defs/design_range"
              - properties:
                  min: {x-domain: thickness, exclusiveMinimum: 0, description: "thinnest IPMC [m], in (0, inf)"}
                  max: {x-domain: thickness, exclusiveMinimum: 0, description: "thickest IPMC [m], in (0, inf)"}
            default: {min: 1.0e-4, max: 5.0e-4}
            description: IPMC thickness h [m]
          clamp_length:
            allOf:
              - $ref: "#/$defs/design_range"
              - properties:
                  min: {x-domain: clamp_length, minimum: 0, description: "shortest clamped length [m], in [0, inf)"}
                  max: {x-domain: clamp_length, minimum: 0, description: "longest clamped length [m], in [0, inf)"}
            default: {min: 0.0, max: 0.0}
            description: clamped electroded length L_c [m]; default fixed at 0 (it adds mass only, so every optimum has L_c = 0)
          voltage:
            allOf:
              - $ref: "#/$defs/design_range"
              - properties:
                  min: {x-domain: voltage, exclusiveMinimum: 0, maximum: 7, description: "lowest drive voltage [V], in (0, 7]"}
                  max: {x-domain: voltage, exclusiveMinimum: 0, maximum: 7, description: "highest drive voltage [V], in (0, 7]"}
            default: {min: 0.5, max: 7.0}
            description: amplitude of the harmonic drive voltage [V]
          pitch:
            allOf:
              - $ref: "#/$defs/design_range"
              - properties:
                  min: {x-domain: pitch, minimum: -45, maximum: 45, description: "lowest pitch [deg], in [-45, 45]"}
                  max: {x-domain: pitch, minimum: -45, maximum: 45, description: "highest pitch [deg], in [-45, 45]"}
            default: {min: 0.0, max: 15.0}
            description: pitch angle of the flapping axis [deg]
          speed:
            allOf:
              - $ref: "#/$defs/design_range"
              - properties:
                  min: {x-domain: speed, exclusiveMinimum: 0, maximum: 100, description: "lowest flight speed [m/s], in (0, 100]"}
                  max: {x-domain: speed, exclusiveMinimum: 0, maximum: 100, description: "highest flight speed [m/s], in (0, 100]"}
            default: {min: 1.0, max: 10.0}
            description: flight speed [m/s]
        default: {}
      objectives:
        type: array
        minItems: 2
        maxItems: 2
        items: {$ref: "#/$defs/design_objective"}
        default: [{output: net_lift_pair, sense: max}, {output: power_pair, sense: min}]
        description: the two objectives of the fronts, in order (distinct outputs)
      constraints:
        type: object
        additionalProperties: false
        description: >
          model-validity limit; thrust >= 0 (the self-propelled main front; the towed front
          drops it) and net lift of the pair > 0 (both fronts) always apply
        properties:
          max_flapping_angle:
            type: [number, string]
            exclusiveMinimum: 0
            exclusiveMaximum: 90
            pattern: "^measured$"
            default: measured
            description: "model-validity limit on the flapping angle [deg], in (0, 90), or `measured`: with structure linear the linear beam's measured limit (ipmc/data/validity_limit.json, benchmarks/validity_limit.py: where its flapping angle is 5 % off the Cosserat rod's), with structure large_amplitude the fast model's measured reach (summary.fast_limit_deg) - beyond it a design is outside the model's validity and never on a front"
        default: {}
      seed:
        type: integer
        minimum: 0
        maximum: 4294967291
        default: 20240613
        description: "seed [1]: the sample uses seed, seed + 1, seed + 2; the polishing seed + 3; the robustness draws seed + 4"
      sample:
        type: object
        additionalProperties: false
        description: the nested space-filling sample (geometries x operating points) through the solver, fanned out in chunk jobs
        properties:
          design: {enum: [sobol, lhs, random], default: sobol, description: "sampling design (ipmc.study.experiments.unit_design); sobol needs powers of two"}
          n_geometries: {type: integer, minimum: 1, maximum: 1048576, default: 16384, description: "space-filling geometries [1], 1 to 2^20"}
          n_conditions: {type: integer, minimum: 1, maximum: 65536, default: 128, description: "operating points per geometry [1], 1 to 2^16"}
          chunk_size: {type: integer, minimum: 1, maximum: 10000000, default: 262144, description: "design points per chunk job [1], a multiple of n_conditions (whole geometries)"}
        default: {}
      polish:
        type: object
        additionalProperties: false
        description: local polishing of each front (ipmc.analysis.design_search.polish.polish_front), one job per front
        properties:
          rounds: {type: integer, minimum: 0, maximum: 10, default: 2, description: "polishing rounds [1] (0 - the sample's exact fronts)"}
          max_centers: {type: integer, minimum: 1, maximum: 1024, default: 64, description: "front designs refined and converged per round [1]"}
          max_starts: {type: integer, minimum: 0, maximum: 64, default: 4, description: "SLSQP starts per round [1] (0 - no SLSQP)"}
          refine_rounds: {type: integer, minimum: 0, maximum: 200, default: 24, description: "local-sampling rounds of the refinement [1]"}
          refine_n_local: {type: integer, minimum: 1, maximum: 4096, default: 128, description: "samples per centre and refinement round [1]"}
          converge_rounds: {type: integer, minimum: 0, maximum: 400, default: 40, description: "rounds of the convergence of single designs [1]"}
          converge_n_local: {type: integer, minimum: 1, maximum: 4096, default: 32, description: "samples per design and convergence round [1]"}
          slsqp_max_iter: {type: integer, minimum: 1, maximum: 1000, default: 20, description: "SLSQP iterations per start and objective [1]"}
        default: {}
      robustness:
        type: object
        additionalProperties: false
        description: the self-propelled front's designs under the uncertain inputs of a monte_carlo study (material and geometry draws)
        properties:
          study:
            type: string
            default: monte_carlo
            description: the monte_carlo study whose `parameters` (distributions) are drawn; must name a monte_carlo study unless enabled is false
          n_samples: {type: integer, minimum: 2, maximum: 65536, default: 1024, description: "draws per design [1], 2 to 2^16 (a power of two for design sobol)"}
          design: {enum: [sobol, lhs, random], default: sobol, description: "design of the draws (ipmc.study.experiments.sample_inputs)"}
          conf_level: {type: number, minimum: 0.5, maximum: 0.9999, default: 0.95, description: "level of the P(success) interval [1]"}
          interval: {enum: [wilson, clopper_pearson], default: wilson, description: "binomial interval of P(success)"}
        default: {}
      lowest_voltage:
        type: object
        additionalProperties: false
        description: >
          per geometry of a grid over the box (clamp length at its lower bound: the clamp adds
          mass only) and per species, the lowest voltage at which the pair lifts its own
          weight while self-propelled (ipmc.analysis.design_search.voltage)
        properties:
          n_length: {type: integer, minimum: 1, maximum: 200, default: 5, description: "grid lengths over the box [1]"}
          n_width: {type: integer, minimum: 1, maximum: 200, default: 4, description: "grid widths over the box [1]"}
          n_thickness: {type: integer, minimum: 1, maximum: 200, default: 4, description: "grid thicknesses over the box [1]"}
          n_voltage: {type: integer, minimum: 2, maximum: 1000, default: 66, description: "voltage grid over the box [1] before the bisection"}
          n_pitch: {type: integer, minimum: 1, maximum: 200, default: 16, description: "pitch grid over the box [1]"}
          n_speed: {type: integer, minimum: 1, maximum: 200, default: 19, description: "speed grid over the box [1]"}
          n_bisect: {type: integer, minimum: 0, maximum: 40, default: 12, description: "bisection steps of the voltage bracket [1]"}
        default: {}
      species:
        $ref: "#/$defs/species_list"
        default: [aeshna_multicolor, anax_parthenope_julius, sympetrum_frequens]
        description: wings placed against the fronts at their own operating points (ipmc.seed.SPECIES)
      operating_point:
        type: object
        additionalProperties: false
        description: the species' own operating points
        properties:
          voltage: {type: number, x-domain: voltage, exclusiveMinimum: 0, maximum: 7, default: 1.0, description: "drive amplitude [V], in (0, 7]"}
          pitch: {type: number, x-domain: pitch, minimum: -45, maximum: 45, default: 6.5, description: "pitch of the flapping axis [deg], in [-45, 45]"}
          speed:
            type: object
            minProperties: 1
            description: flight speed per species [m/s], each in (0, 100]; every species of design.species needs one
            propertyNames:
              enum: [aeshna_multicolor, anax_parthenope_julius, sympetrum_frequens, validation_beam]
              description: a wing of ipmc.seed.SPECIES
            additionalProperties:
              type: number
              x-domain: speed
              exclusiveMinimum: 0
              maximum: 100
              description: flight speed [m/s], in (0, 100]
            default: {aeshna_multicolor: 7.1, anax_parthenope_julius: 5.1, sympetrum_frequens: 4.0}
        default: {}
      uvlm:
        type: object
        additionalProperties: false
        description: >
          recheck of the self-propelled front's picks by direct UVLM runs (ipmc.physics.uvlm,
          one job per pick; rigid kinematics for method section75, elastic for strip)
        properties:
          enabled: {type: boolean, default: true, description: "run the UVLM recheck"}
          n_chordwise: {type: integer, x-domain: n_chordwise, minimum: 1, maximum: 64, default: 3, description: "chordwise panels [1], in [1, 64] (ipmc.physics.uvlm_lattice)"}
          n_spanwise: {type: integer, x-domain: n_spanwise, minimum: 1, maximum: 64, default: 8, description: "spanwise panels per wing [1], in [1, 64]"}
          steps_per_cycle: {type: integer, x-domain: steps_per_cycle, minimum: 8, maximum: 512, multipleOf: 2, default: 32, description: "time steps per flapping cycle [1], in [8, 512]; even and >= 16 (the time extrapolation's second run takes half)"}
          n_cycles: {type: integer, x-domain: n_cycles, minimum: 1, maximum: 20, default: 2, description: "flapping cycles simulated [1], in [1, 20] (the last is averaged)"}
        default: {}
      mf:
        type: object
        additionalProperties: false
        description: >
          the multi-fidelity UVLM-level search (ipmc.stages.design_mf): a surrogate rho f_strip
          + beta + delta over the design box (attached flow, strip-valid designs), initial
          space-filling UVLM runs, rounds of UVLM batches chosen by the expected improvement of
          net lift at fixed power levels times the probability of thrust >= 0, held-out runs for
          its audit (results/design/mf_audit.nc), the verified front in front.nc
        properties:
          enabled: {type: boolean, default: true, description: "run the UVLM-level search"}
          n_initial: {type: integer, minimum: 6, maximum: 4096, default: 48, description: "initial space-filling UVLM training runs [1]"}
          n_holdout: {type: integer, minimum: 1, maximum: 4096, default: 48, description: "held-out space-filling UVLM runs [1] (the audit only: never fitted on or selected with)"}
          n_candidates: {type: integer, minimum: 16, maximum: 1048576, default: 16384, description: "space-filling acquisition candidates [1] (strip model only; a power of two)"}
          rounds: {type: integer, minimum: 0, maximum: 64, default: 3, description: "acquisition rounds [1] after the initial runs"}
          batch_size: {type: integer, minimum: 1, maximum: 1024, default: 8, description: "UVLM runs per round [1] (one per power level)"}
          points_per_job: {type: integer, minimum: 1, maximum: 4096, default: 16, description: "UVLM runs per Snakemake job [1]"}
          seed: {type: integer, minimum: 0, maximum: 4294967295, default: 20240614, description: "initial points seed, held-out seed + 1, candidates seed + 2 [1]"}
          calibrate: {type: boolean, default: true, description: "scale the intervals by the leave-one-out quantile of the training runs (ipmc.analysis.design_search.mf)"}
          max_iterations: {type: integer, minimum: 1, maximum: 100, default: 10, description: "alternations of GLS and the GP fit [1]"}
          gp:
            $ref: "#/$defs/gp"
            default: {}
          uvlm:
            type: object
            additionalProperties: false
            description: the UVLM discretisation of the search's runs (docs/model.md sec. 6.2)
            properties:
              n_chordwise: {type: integer, x-domain: n_chordwise, minimum: 1, maximum: 64, default: 3, description: "chordwise panels [1], in [1, 64]"}
              n_spanwise: {type: integer, x-domain: n_spanwise, minimum: 1, maximum: 64, default: 6, description: "spanwise panels per wing [1], in [1, 64]"}
              steps_per_cycle: {type: integer, x-domain: steps_per_cycle, minimum: 8, maximum: 512, multipleOf: 2, default: 24, description: "time steps per flapping cycle [1], in [8, 512]; even"}
              n_cycles: {type: integer, x-domain: n_cycles, minimum: 1, maximum: 20, default: 2, description: "flapping cycles simulated [1], in [1, 20]"}
              time_extrapolation: {type: boolean, default: true, description: "Richardson extrapolation from a second run at half the steps"}
            default: {}
        default: {}
  gp:
    type: object
    additionalProperties: false
    description: the Gaussian process (ipmc.analysis.surrogate.fit)
    properties:
      nu: {enum: [0.5, 1.5, 2.5], default: 2.5, description: "Matern smoothness [1] (2.5: twice differentiable)"}
      n_starts: {type: integer, minimum: 1, maximum: 51, default: 4, description: "starts of the hyperparameter optimiser [1], the initial guess (the previous fit in a refit) included, the rest random"}
      seed: {type: integer, minimum: 0, maximum: 4294967295, default: 0, description: "seed of the random optimiser starts [1] (a refit to n training points uses seed + n)"}
      length_scale_bounds: {type: array, minItems: 2, maxItems: 2, items: {type: number, exclusiveMinimum: 0}, default: [1.0e-2, 1.0e+3], description: "bounds of the length scales [1], fractions of each input's range"}
      constant_bounds: {type: array, minItems: 2, maxItems: 2, items: {type: number, exclusiveMinimum: 0}, default: [1.0e-3, 1.0e+4], description: "bounds of the signal variance [1], normalised target squared"}
      noise_bounds: {type: array, minItems: 2, maxItems: 2, items: {type: number, exclusiveMinimum: 0}, default: [1.0e-8, 1.0e-1], description: "bounds of the white-noise variance [1], normalised target squared"}
      variance_calibration: {enum: [loo, ml], default: loo, description: "loo - rescale the variances by leave-one-out residuals (calibrated intervals); ml - plain maximum likelihood"}

  # ------------------------------------------------------------------------------------------
  # stage `fidelity`: workflow/rules/fidelity.smk
  # ------------------------------------------------------------------------------------------
  fidelity_target:
    enum: [lift, thrust, net_lift_pair, power]
    description: an output modelled at both fidelities - lift, thrust, power of one wing [N, N, W], net lift of a pair [N]

  fidelity:
    type: object
    additionalProperties: false
    description: UVLM runs (PteraSoftware) at space-filling designs per species beside the strip theory, and a multi-fidelity surrogate rho f_strip + beta + delta per target
    properties:
      enabled: {$ref: "#/$defs/enabled", default: true}
      study:
        type: string
        default: monte_carlo
        description: the monte_carlo study supplying the uncertain inputs (their distributions), the species and the nominal model
      species:
        oneOf:
          - type: "null"
          - $ref: "#/$defs/species_list"
        default: null
        description: wings run through the UVLM (ipmc.seed.SPECIES); null - the study's species
      kinematics:
        enum: [rigid, elastic]
        default: rigid
        description: UVLM wing motion and the strip integration it stands beside - rigid (rotation about the root hinge) with section75, elastic (the beam's deflection shape) with strip
      uvlm:
        type: object
        additionalProperties: false
        description: the UVLM discretisation (ipmc.physics.uvlm.uvlm_performance; converged defaults, docs/model.md sec. 6.2)
        properties:
          n_chordwise: {type: integer, x-domain: n_chordwise, minimum: 1, maximum: 64, default: 3, description: "chordwise panels per wing [1], in [1, 64]"}
          n_spanwise: {type: integer, x-domain: n_spanwise, minimum: 1, maximum: 64, default: 8, description: "spanwise panels per wing [1], in [1, 64]"}
          steps_per_cycle: {type: integer, x-domain: steps_per_cycle, minimum: 8, maximum: 512, default: 32, description: "time steps per flapping cycle [1], in [8, 512]; even and >= 16 with time_extrapolation"}
          n_cycles: {type: integer, x-domain: n_cycles, minimum: 1, maximum: 20, default: 2, description: "flapping cycles of a run [1], in [1, 20]; the means are over the last one"}
          time_extrapolation: {type: boolean, default: true, description: "Richardson extrapolation in the time step from a second run at half the steps (removes the first-order time-step error)"}
        default: {}
      inputs:
        type: object
        additionalProperties: false
        description: the design box of the UVLM points (as the surrogate stage's)
        properties:
          quantile:
            type: number
            exclusiveMinimum: 0
            maximum: 0.25
            default: 1.0e-3
            description: q [1], in (0, 0.25] - the box of each uncertain input is its marginal's [q, 1 - q] quantiles
          voltage:
            allOf:
              - $ref: "#/$defs/surrogate_range"
              - properties:
                  min: {x-domain: voltage, exclusiveMinimum: 0, maximum: 7, description: "lowest voltage [V], in (0, 7]"}
                  max: {x-domain: voltage, exclusiveMinimum: 0, maximum: 7, description: "highest voltage [V], in (0, 7]"}
            default: {min: 0.5, max: 2.0}
            description: drive-voltage range [V], in (0, 7]
          speed:
            allOf:
              - $ref: "#/$defs/surrogate_range"
              - properties:
                  min: {x-domain: speed, exclusiveMinimum: 0, maximum: 100, description: "lowest speed [m/s], in (0, 100]"}
                  max: {x-domain: speed, exclusiveMinimum: 0, maximum: 100, description: "highest speed [m/s], in (0, 100]"}
            default: {min: 2.0, max: 8.0}
            description: flight-speed range [m/s], in (0, 100]
          pitch:
            oneOf:
              - type: "null"
              - allOf:
                  - $ref: "#/$defs/surrogate_range"
                  - properties:
                      min: {x-domain: pitch, minimum: -45, maximum: 45, description: "lowest pitch [deg], in [-45, 45]"}
                      max: {x-domain: pitch, minimum: -45, maximum: 45, description: "highest pitch [deg], in [-45, 45]"}
            default: null
            description: pitch range [deg], in [-45, 45], to make pitch an input; null - the study's pitch (fixed if it has one value, else an input over its range)
        default: {}
      design:
        type: object
        additionalProperties: false
        description: the space-filling designs (ipmc.study.experiments.unit_design); training seed, test seed + 1; the UVLM runs points_per_job points per job
        properties:
          kind:
            enum: [lhs, sobol, random]
            default: lhs
            description: lhs (Latin hypercube), sobol (scrambled; both sizes powers of two) or random
          n_train: {type: integer, minimum: 8, maximum: 1000, default: 48, description: "training points run through the UVLM [1], 8 to 1000"}
          n_test: {type: integer, minimum: 4, maximum: 1000, default: 16, description: "held-out test points run through the UVLM [1] (the audit), 4 to 1000"}
          seed: {type: integer, minimum: 0, maximum: 4294967294, default: 20240613, description: "seed of the training design [1] (test: seed + 1)"}
        default: {}
      targets:
        type: array
        minItems: 1
        uniqueItems: true
        items: {$ref: "#/$defs/fidelity_target"}
        default: [lift, thrust, net_lift_pair, power]
        description: outputs given a multi-fidelity surrogate
      calibrate: {type: boolean, default: true, description: "scale every interval of the multi-fidelity surrogates by the leave-one-out quantile of their training points (ipmc.analysis.fidelity.calibrate); false - the GP's own intervals"}
      attached_min:
        type: number
        exclusiveMinimum: 0
        maximum: 1
        default: 1.0
        description: a point is attached flow when the strip model's attached fraction is at least this [1], in (0, 1] (1 - fully attached, to 1e-9); the surrogates are fitted and audited on attached points only
      operating_points:
        type: object
        additionalProperties: false
        description: the species' own operating points at UVLM fidelity beside the strip theory (ipmc.stages.fidelity_points) - the nominal wing of each species of the stage at every voltage at every speed, one UVLM run per point, one job per species
        properties:
          enabled: {type: boolean, default: true, description: "run the job (one per species of the stage)"}
          voltage:
            type: array
            minItems: 1
            maxItems: 8
            uniqueItems: true
            items: {type: number, x-domain: voltage, exclusiveMinimum: 0, maximum: 7, description: "voltage [V], in (0, 7]"}
            default: [1.0]
            description: drive voltages [V], in (0, 7], 1 to 8 of them
          speed:
            type: array
            minItems: 1
            maxItems: 8
            uniqueItems: true
            items: {type: number, x-domain: speed, exclusiveMinimum: 0, maximum: 100, description: "speed [m/s], in (0, 100]"}
            default: [3.0, 5.0]
            description: flight speeds [m/s], in (0, 100], 1 to 8 of them
          pitch:
            oneOf:
              - type: "null"
              - {type: number, x-domain: pitch, minimum: -45, maximum: 45, description: "pitch [deg], in [-45, 45]"}
            default: null
            description: pitch [deg], in [-45, 45]; null - the study's pitch (it must have one value)
        default: {}
      points_per_job: {type: integer, minimum: 1, maximum: 4096, default: 16, description: "UVLM design points run by one Snakemake job, in point order [1]: each job pays the start of a process and PteraSoftware's import (about 3 CPU s), each point 1.5-3.4 s at the default discretisation; the results do not depend on it"}
      max_iterations: {type: integer, minimum: 1, maximum: 100, default: 20, description: "most alternations of the GLS (rho, beta) and the GP fit of delta [1]; they stop earlier when the likelihood stops improving"}
      gp:
        $ref: "#/$defs/gp"
        default: {}
      sobol:
        type: object
        additionalProperties: false
        description: UVLM-level Sobol indices per species at the sensitivity stage's operating point, through the multi-fidelity surrogates (ipmc.stages.fidelity_sobol), with posterior intervals and the surrogates' held-out audit beside them
        properties:
          enabled: {type: boolean, default: true, description: "run the job (needs sensitivity.enabled and its operating point inside the fidelity box)"}
          targets:
            type: array
            minItems: 1
            uniqueItems: true
            items: {$ref: "#/$defs/fidelity_target"}
            default: [net_lift_pair, thrust]
            description: outputs analysed; each must be one of fidelity.targets
          n_base: {$ref: "#/$defs/power_of_two", default: 1024, description: "base samples N [1], power of two: N (D + 2) points per realization"}
          n_realizations: {type: integer, minimum: 2, maximum: 100000, default: 50, description: "joint realizations K of the multi-fidelity posterior [1]"}
          n_bootstrap: {type: integer, minimum: 10, maximum: 10000, default: 100, description: "bootstrap resamples per realization [1], 10 to 10000"}
          conf_level: {type: number, minimum: 0.5, maximum: 0.999, default: 0.95, description: "probability of the posterior intervals [1], in [0.5, 0.999]"}
          seed: {type: integer, minimum: 0, maximum: 4294967293, default: 7, description: "seed of the scrambled Sobol sequence [1] (bootstrap: seed + 1, realizations: seed + 2)"}
          coverage_min: {type: number, minimum: 0, maximum: 1, default: 0.75, description: "held-out coverage of the surrogate's 90 % intervals below which its indices are marked 'intervals optimistic' [1], in [0, 1]"}
        default: {}
