$schema: "https://json-schema.org/draft/2020-12/schema"
title: Configuration of the Gupta-Ness-Haeri reproduction (one resolved preset)
description: >
  One preset of config.yaml after merging it onto `paper`.  Units: d_p = 1 (reference diameter),
  m = 1 (mass of a d_p sphere of density rho = 6/pi), g = 1; times in sqrt(d_p/g); angles in degrees.
  Every default is the paper's value.  Keys under physics, scenes.* and cases.*.vars are deck
  variables: they reach the LAMMPS/LIGGGHTS decks unchanged as `-var NAME VALUE`.
type: object
additionalProperties: false
properties:
  results_dir:
    type: string
    description: "Folder (relative to the working directory, no `..`, no leading `/` or `-`) that receives every output of this preset [path]."
    default: results
    minLength: 1
    pattern: "^[A-Za-z0-9_][A-Za-z0-9_.-]*(/[A-Za-z0-9_][A-Za-z0-9_.-]*)*/?$"
  engines:
    type: array
    description: "DEM engines to run, each case on each engine [-]. Known: liggghts (quasi-2D monolayer), lammps (true 2D)."
    default: [liggghts, lammps]
    minItems: 1
    uniqueItems: true
    items:
      type: string
      enum: [liggghts, lammps]
  seeds:
    type: array
    description: "Random seeds of the particle insertion, one simulation per seed [-]; 1 <= seed <= 900000000 (LAMMPS/LIGGGHTS seeds are positive ints; LIGGGHTS wants primes > 10000, the decks map the seed)."
    default: [1]
    minItems: 1
    uniqueItems: true
    items: {type: integer, minimum: 1, maximum: 900000000}
  ifc:
    type: object
    description: "The Isolated Frictionless Cluster model (paper Figs. 2-3)."
    default: {}
    additionalProperties: false
    properties:
      step:
        type: number
        description: "Grid step of theta2 and theta3 [deg]; 0.1 <= step <= 10 (the paper does not state it)."
        default: 1.0
        minimum: 0.1
        maximum: 10.0
      sampling:
        type: string
        description: "Grid sampling: nodes (node-inclusive) or centred (cell-centred) [-]."
        default: nodes
        enum: [nodes, centred]
  physics:
    type: object
    description: "Contact physics, passed to inputs/common/physics.in (paper, section Simulation)."
    default: {}
    additionalProperties: false
    properties:
      kn_hat:
        type: number
        description: "Normal stiffness k_n [m g / d_p]; 1e3 <= k_n <= 1e9 (paper: 1e6)."
        default: 1.0e+6
        minimum: 1.0e+3
        maximum: 1.0e+9
      gn_hat:
        type: number
        description: "Normal damping gamma_n [m sqrt(g/d_p)]; 0 <= gamma_n < 2 sqrt(2 k_n m) (critical damping; paper: 317). Checked against kn_hat by the workflow."
        default: 317.0
        minimum: 0.0
        maximum: 1.0e+6
      mu:
        type: number
        description: "Coulomb friction coefficient [-]; 0 <= mu <= 2 (paper: 0.5)."
        default: 0.5
        minimum: 0.0
        maximum: 2.0
      # the bounds 0.05 (below, `then`) and 0.64 restate dt_max_frac and dt_max_frac_hard of
      # inputs/common/physics.in, their one definition; tests/test_workflow.py checks they agree
      dt_frac:
        type: number
        description: >-
          Timestep as a fraction of the collision time t_c [-]; 0 < dt/t_c <= 0.05 (t_c/20) unless
          physics.allow_large_timestep is true, then dt/t_c <= 0.64 (2/pi: velocity-Verlet stability
          limit dt < 2/omega of one undamped contact). Paper: 0.01.
        default: 0.01
        exclusiveMinimum: 0.0
        maximum: 0.64
      allow_large_timestep:
        type: boolean
        description: "Explicit override: allow dt/t_c above 0.05 (for stability studies; the decks then detect and report blow-ups) [-]."
        default: false
    if:
      not:
        properties: {allow_large_timestep: {const: true}}
        required: [allow_large_timestep]
    then:
      properties:
        dt_frac:
          description: "Timestep dt/t_c without physics.allow_large_timestep: 0 < dt/t_c <= 0.05."
          maximum: 0.05
  scenes:
    type: object
    description: "Default deck parameters of each scene; every key is a deck variable."
    default: {}
    additionalProperties: false
    properties:
      hopper: {$ref: "#/$defs/hopper", default: {}}
      shaken: {$ref: "#/$defs/shaken", default: {}}
      shear: {$ref: "#/$defs/shear", default: {}}
  cases:
    type: object
    description: "The run matrix: each case is one scene with optional overrides of its deck parameters; run for every engine and seed."
    default:
      hopper30: {scene: hopper, vars: {psi: 30.0}}
      hopper45: {scene: hopper, vars: {psi: 45.0}}
      hopper60: {scene: hopper, vars: {psi: 60.0}}
      shaken: {scene: shaken}
      shear: {scene: shear}
    minProperties: 1
    propertyNames:
      pattern: "^[a-z][a-z0-9_]*$"
      description: "Case names: lower-case letters, digits, underscores (they become folder names)."
    additionalProperties: {$ref: "#/$defs/case"}
  analysis:
    type: object
    description: "Post-processing (postproc analyse)."
    default: {}
    additionalProperties: false
    properties:
      alpha_max:
        type: number
        description: "Force-chain threshold alpha_max [deg]; 0 < alpha_max <= 90 (paper Fig. 4: 90 keeps every contact)."
        default: 90.0
        exclusiveMinimum: 0.0
        maximum: 90.0
      dim:
        type: integer
        description: "Dimension of the stress analysis [-]: 2 (xy block, the paper) or 3."
        default: 2
        enum: [2, 3]
      n_boot:
        type: integer
        description: "Bootstrap replicas (snapshots resampled as blocks) for the 95 % bands of the CDFs [-]; 10 <= n <= 100000."
        default: 200
        minimum: 10
        maximum: 100000
      convention:
        type: string
        description: "Name of the analysis convention (a key of analysis.conventions) of the main analysis: Fig. 4, the parquet tables and the report's lead [-]."
        default: authors_chains
        pattern: "^[a-z][a-z0-9_]*$"
      conventions:
        type: object
        description: >-
          Named analysis conventions [-]. Every run of the fidelity study is analysed under each
          convention that fidelity.conventions lists, without re-simulating (postproc analyse
          --tensor/--sigma1/--lever/--min-contacts/--pile-phi).
        default:
          authors_chains: {tensor: unsymmetrised, sigma1: 3d, lever: overlap, min_contacts: 1, sample: chains}
          symmetric: {tensor: symmetric, sigma1: in-plane}
        minProperties: 1
        propertyNames: {pattern: "^[a-z][a-z0-9_]*$"}
        additionalProperties: {$ref: "#/$defs/convention"}
  fidelity:
    type: object
    description: >-
      The study behind the verdict on each statement of the paper (snakemake fidelity ->
      <results_dir>/fidelity/statements.csv): the conventions every run is analysed under and the
      lever runs, each a case of the matrix with one setting changed.
    default: {}
    additionalProperties: false
    properties:
      conventions:
        type: array
        description: "Names of analysis.conventions under which every default case is analysed; it holds analysis.convention, and the first other one is shown beside it in the report [-]."
        default: [authors_chains, symmetric]
        minItems: 1
        uniqueItems: true
        items: {type: string, pattern: "^[a-z][a-z0-9_]*$"}
      lever_conventions:
        type: array
        description: "Names of analysis.conventions under which every lever run is analysed [-]."
        default: [authors_chains, symmetric]
        minItems: 1
        uniqueItems: true
        items: {type: string, pattern: "^[a-z][a-z0-9_]*$"}
      levers:
        type: object
        description: "Lever runs: case name -> a case of the matrix (scene, vars, physics, engines) with its family and the default case it varies [-]."
        default: {}
        propertyNames:
          pattern: "^[a-z][a-z0-9_]*$"
          description: "Lever names: lower-case letters, digits, underscores (they become folder names)."
        additionalProperties: {$ref: "#/$defs/lever"}
  resources:
    type: object
    description: "MPI ranks, launcher and cluster limits of the simulation jobs, per engine."
    default: {}
    additionalProperties: false
    properties:
      liggghts: {$ref: "#/$defs/engine_resources", default: {}}
      lammps: {$ref: "#/$defs/engine_resources", default: {}}

$defs:
  n_particles:
    type: integer
    description: "Number of particles, equimolar mixture of diameters 0.95, 1.0, 1.05 d_p [-]; 20 <= N <= 200000 (paper: ~5000)."
    default: 5000
    minimum: 20
    maximum: 200000
  psi:
    type: number
    description: "Hopper wall inclination psi [deg]; 0 < psi < 90 (paper: 30, 45, 60)."
    default: 60.0
    exclusiveMinimum: 0.0
    exclusiveMaximum: 90.0
  wall_length:
    type: number
    description: "Hopper wall edge length [d_p]; 5 <= L <= 1000 (paper: 90)."
    default: 90.0
    minimum: 5.0
    maximum: 1000.0
  opening:
    type: number
    description: "Hopper opening width [d_p]; 3 <= w <= 500 (paper: 30, wide enough not to clog)."
    default: 30.0
    minimum: 3.0
    maximum: 500.0
  steps_transient:
    type: integer
    description: "Timesteps run before any output (transient) [steps]; 0 <= n <= 1e9."
    default: 400000
    minimum: 0
    maximum: 1000000000
  steps_sample:
    type: integer
    description: "Timesteps of the sampled (dumped) window after the transient [steps]; 1 <= n <= 1e9."
    default: 400000
    minimum: 1
    maximum: 1000000000
  dump_every:
    type: integer
    description: "Interval between dumped snapshots [steps]; 1 <= n <= 1e8 (and <= steps_sample, checked by the workflow)."
    default: 20000
    minimum: 1
    maximum: 100000000
  steady_check:
    type: integer
    description: "1: end the transient at the first block where the steady-state test passes, capped at steps_transient; 0: always run steps_transient [-] (default and test: inputs/common/steady.in)."
    default: 1
    enum: [0, 1]
  steady_block_time:
    type: number
    description: "Hopper: block length of the steady-state test [sqrt(d_p/g)]; 0 < t <= 1e4 (default: inputs/common/steady.in)."
    default: 1.0
    exclusiveMinimum: 0.0
    maximum: 10000.0
  steady_periods:
    type: integer
    description: "Shaken hopper: block length of the steady-state test in shaking periods [-]; 1 <= n <= 1000 (default: inputs/common/steady.in)."
    default: 1
    minimum: 1
    maximum: 1000
  steady_block_strain:
    type: number
    description: "Shear: block length of the steady-state test [strain]; 0 < strain <= 10 (default: inputs/common/steady.in)."
    default: 0.02
    exclusiveMinimum: 0.0
    maximum: 10.0
  steady_tol:
    type: number
    description: "Steady-state test: largest |drift| / mean of a watched quantity across the last four blocks [-]; 0 < tol <= 10 (defaults: inputs/common/steady.in)."
    exclusiveMinimum: 0.0
    maximum: 10.0
  hopper:
    type: object
    description: "Periodic gravity-driven hopper (paper Fig. 4(a)[i])."
    additionalProperties: false
    properties:
      n_particles: {$ref: "#/$defs/n_particles"}
      psi: {$ref: "#/$defs/psi"}
      wall_length: {$ref: "#/$defs/wall_length"}
      opening: {$ref: "#/$defs/opening"}
      steps_transient: {$ref: "#/$defs/steps_transient"}
      steps_sample: {$ref: "#/$defs/steps_sample"}
      dump_every: {$ref: "#/$defs/dump_every"}
      steady_block_time: {$ref: "#/$defs/steady_block_time"}
      steady_check: {$ref: "#/$defs/steady_check"}
      steady_tol_fill: {$ref: "#/$defs/steady_tol", default: 0.01}
      steady_tol_discharge: {$ref: "#/$defs/steady_tol", default: 0.05}
      engine_vars: {$ref: "#/$defs/engine_vars"}
  shaken:
    type: object
    description: "Hopper under simple harmonic motion (paper: amplitude 8 d_p, period 640 t_c; psi not stated, default 60)."
    additionalProperties: false
    properties:
      n_particles: {$ref: "#/$defs/n_particles"}
      psi: {$ref: "#/$defs/psi"}
      wall_length: {$ref: "#/$defs/wall_length"}
      opening: {$ref: "#/$defs/opening"}
      amplitude:
        type: number
        description: "Shaking amplitude [d_p]; 0 <= A <= 100 (paper: 8)."
        default: 8.0
        minimum: 0.0
        maximum: 100.0
      period_tc:
        type: number
        description: "Shaking period [t_c]; 10 <= T/t_c <= 1e7 (paper: 640)."
        default: 640.0
        minimum: 10.0
        maximum: 1.0e+7
      overlap_max:
        type: number
        description: "Guard limit on the largest overlap |f_n|/k_n at k_n = kn_ref = 1e6 [d_p]; the decks stop a run
          above overlap_max kn_ref/k_n (inputs/common/physics.in: the limit follows the stiffness; default 0.05).
          The shaken walls move at up to 2 pi amplitude/period (35 sqrt(g d_p) at the paper's settings), and one
          grain hit at speed v overlaps v sqrt(m/k_n) = 0.035 d_p at k_n = 1e6."
        default: 0.1
        exclusiveMinimum: 0.0
        maximum: 0.5
      steps_transient: {$ref: "#/$defs/steps_transient"}
      steps_sample: {$ref: "#/$defs/steps_sample"}
      dump_every: {$ref: "#/$defs/dump_every"}
      steady_periods: {$ref: "#/$defs/steady_periods"}
      steady_check: {$ref: "#/$defs/steady_check"}
      steady_tol_fill: {$ref: "#/$defs/steady_tol", default: 0.01}
      steady_tol_discharge: {$ref: "#/$defs/steady_tol", default: 0.05}
      engine_vars: {$ref: "#/$defs/engine_vars"}
  shear:
    type: object
    description: "Simple shear without gravity, Lees-Edwards periodic (paper Fig. 4(a)[ii])."
    additionalProperties: false
    properties:
      n_particles: {$ref: "#/$defs/n_particles"}
      phi:
        type: number
        description: >-
          Area fraction phi [-]; 0.1 <= phi < 0.84, below the 2D random-close-packing limit of
          near-monodisperse disks (phi_rcp ~ 0.84; hexagonal order would set in above). Paper: 0.82.
        default: 0.82
        minimum: 0.1
        exclusiveMaximum: 0.84
      gdot_hat:
        type: number
        description: "Shear rate gdot / (k_n/(rho d_p^3))^(1/2) with rho = 6/pi [-]; 1e-8 <= rate <= 1e-2 (paper: 8.23e-6)."
        default: 8.23e-6
        minimum: 1.0e-8
        maximum: 1.0e-2
      steps_compress:
        type: integer
        description: "Timesteps of the compression from the random insertion to phi, before shearing [steps]; 100 <= n <= 1e8 (not in the paper; too fast a compression makes large overlaps, which the decks refuse)."
        default: 50000
        minimum: 100
        maximum: 100000000
      steps_relax:
        type: integer
        description: "Timesteps of damped relaxation at phi after the compression, before shearing [steps]; 0 <= n <= 1e8 (not in the paper)."
        default: 10000
        minimum: 0
        maximum: 100000000
      steps_transient: {$ref: "#/$defs/steps_transient", default: 2000000}
      steps_sample: {$ref: "#/$defs/steps_sample", default: 2000000}
      dump_every: {$ref: "#/$defs/dump_every", default: 100000}
      steady_check: {$ref: "#/$defs/steady_check"}
      steady_block_strain: {$ref: "#/$defs/steady_block_strain"}
      steady_tol_pressure: {$ref: "#/$defs/steady_tol", default: 0.2}
      steady_tol_contacts: {$ref: "#/$defs/steady_tol", default: 0.02}
      engine_vars: {$ref: "#/$defs/engine_vars"}
  engine_vars:
    type: object
    description: >-
      Engine-only deck variables, passed verbatim to that engine's deck as -var NAME VALUE (for knobs one
      engine has and the other has not, e.g. LIGGGHTS nrelax); names and units are those declared in the
      deck (inputs/<engine>/in.<scene>), and the workflow refuses a name the deck does not declare.
    default: {}
    additionalProperties: false
    properties:
      lammps: {$ref: "#/$defs/raw_vars"}
      liggghts: {$ref: "#/$defs/raw_vars"}
  raw_vars:
    type: object
    description: "Deck variable name -> value (number or word) [deck units]."
    default: {}
    propertyNames: {pattern: "^[A-Za-z_][A-Za-z0-9_]*$"}
    additionalProperties:
      type: [number, string, boolean]
      description: "Value of one deck variable, verbatim [the deck's unit]."
  case:
    type: object
    description: "One case of the run matrix."
    additionalProperties: false
    required: [scene]
    properties:
      scene:
        type: string
        description: "Deck to run: inputs/<engine>/in.<scene> [-]."
        enum: [hopper, shaken, shear]
      vars:
        type: object
        description: "Overrides of the scene's deck parameters for this case (same keys, units and bounds as scenes.<scene>)."
        default: {}
      physics:
        type: object
        description: "Overrides of the contact physics for this case only (same keys, units and bounds as physics) [-]."
        default: {}
        additionalProperties: false
        properties:
          kn_hat: {$ref: "#/properties/physics/properties/kn_hat"}
          gn_hat: {$ref: "#/properties/physics/properties/gn_hat"}
          mu: {$ref: "#/properties/physics/properties/mu"}
          dt_frac: {$ref: "#/properties/physics/properties/dt_frac"}
      engines:
        type: array
        description: "Engines this case runs on, a subset of the preset's engines (default: all of them) [-]."
        default: [liggghts, lammps]
        minItems: 1
        uniqueItems: true
        items: {type: string, enum: [liggghts, lammps]}
    allOf: [{$ref: "#/$defs/scene_vars"}]
  scene_vars:
    description: "The vars of a case follow the schema of its scene."
    allOf:
      - if: {properties: {scene: {const: hopper}}}
        then: {properties: {vars: {$ref: "#/$defs/hopper"}}}
      - if: {properties: {scene: {const: shaken}}}
        then: {properties: {vars: {$ref: "#/$defs/shaken"}}}
      - if: {properties: {scene: {const: shear}}}
        then: {properties: {vars: {$ref: "#/$defs/shear"}}}
  lever:
    type: object
    description: "One lever run: a case of the matrix with one setting changed."
    additionalProperties: false
    required: [scene, base, family]
    allOf: [{$ref: "#/$defs/scene_vars"}]
    properties:
      scene: {$ref: "#/$defs/case/properties/scene"}
      vars: {$ref: "#/$defs/case/properties/vars"}
      physics: {$ref: "#/$defs/case/properties/physics"}
      engines: {$ref: "#/$defs/case/properties/engines"}
      why:
        type: string
        description: "One line: what the lever tests (printed in statements.csv) [-]."
        default: ""
        maxLength: 300
        pattern: "^[^\\n]*$"
      base:
        type: string
        description: "The default case (a key of cases) this lever varies [-]."
        pattern: "^[a-z][a-z0-9_]*$"
      family:
        type: string
        description: "The setting the lever changes [-]: friction (mu), packing (shear phi), fill (hopper grains or outlet)."
        enum: [friction, packing, fill]
  convention:
    type: object
    description: "One analysis convention (postproc analyse options)."
    additionalProperties: false
    required: [tensor, sigma1]
    properties:
      tensor:
        type: string
        description: "Principal axes of the symmetric part, or of the unsymmetrised tensor (general eigen-solution; the authors' Force Chain Finder) [-]."
        enum: [symmetric, unsymmetrised]
      sigma1:
        type: string
        description: "sigma1 = the other in-plane eigenvalue, or the largest eigenvalue of the 3x3 tensor (the authors' tool; in a monolayer max(in-plane sigma1, 0)) [-]."
        enum: [in-plane, 3d]
      lever:
        type: string
        description: "Lever arm of the contact force [-]: radius R n, overlap (R - delta/2) n (the authors' tool), contact (dumped contact point), split, auto (the layout's)."
        enum: [auto, radius, overlap, contact, split]
        default: auto
      min_contacts:
        type: integer
        description: "Particles with fewer loaded contacts are rattlers, left out of the statistics [-]; 1 <= n <= 12 (default 2)."
        default: 2
        minimum: 1
        maximum: 12
      sample:
        type: string
        description: "Statistics over every stressed particle, or over force-chain members and chain contacts only (the authors' tool reports chain members; at alpha_max 90 every cluster of >= 3 grains with a compressive minor stress) [-]."
        enum: [stressed, chains]
        default: stressed
      pile_phi:
        type: [number, "null"]
        description: "Dense pile only: the analysis window ends at the pile surface, where the height-binned area fraction first drops below pile_phi [-]; 0 < phi < 1; static hoppers only (default: none, the whole window)."
        default: null
        exclusiveMinimum: 0.0
        exclusiveMaximum: 1.0
      scenes:
        type: array
        description: "Scenes the convention applies to (default: all) [-]."
        default: [hopper, shaken, shear]
        minItems: 1
        uniqueItems: true
        items: {type: string, enum: [hopper, shaken, shear]}
      why:
        type: string
        description: "One line: what the convention is and why it is defensible (printed in statements.csv) [-]."
        default: ""
        maxLength: 300
        pattern: "^[^\\n]*$"
  engine_resources:
    type: object
    description: "Resources of one engine's simulation jobs."
    additionalProperties: false
    properties:
      tasks:
        type: integer
        description: "MPI ranks per simulation [-]; 1 <= tasks <= 4096 (the SLURM plugin needs >= 2 for an MPI job). The job's threads: snakemake runs at most --cores ranks (`--cores 1`: one rank)."
        default: 2
        minimum: 1
        maximum: 4096
      mpi:
        type: string
        description: >-
          MPI launcher command, used as `{mpi} -n {ranks}` [-]: plain words (letters, digits and
          _ . / = : , + @ % ^ -) separated by single blanks, run as an argument list, never by a shell.
          `auto` = the engine's own launcher (LAMMPS: the venv's MPICH mpiexec; LIGGGHTS: Debian's
          OpenMPI mpirun); on a cluster `srun`.
        default: auto
        minLength: 1
        pattern: "^[A-Za-z0-9_./=:,+@%^][A-Za-z0-9_./=:,+@%^-]*( [A-Za-z0-9_./=:,+@%^-]+)*$"
      runtime:
        type: integer
        description: "Wall-clock limit per simulation on a cluster [min]; 1 <= runtime <= 20160."
        default: 1440
        minimum: 1
        maximum: 20160
      mem_mb:
        type: integer
        description: "Memory per simulation job [MB]; 100 <= mem_mb <= 1000000."
        default: 2000
        minimum: 100
        maximum: 1000000
  speed_accuracy:
    # the top-level `speed_accuracy:` section of config.yaml (outside the presets), read by
    # rules/speed_accuracy_lib.smk and, for its command-line defaults, benchmarks/speed_accuracy.py
    # (both through configcheck.speed_accuracy_config)
    type: object
    description: "Speed against accuracy study (snakemake speed_accuracy, benchmarks/speed_accuracy.py): one sweep per lever, cost against the KS distance to a reference run."
    default: {}
    additionalProperties: false
    properties:
      levers:
        type: array
        description: "Levers swept by rule speed_accuracy, one CSV and chart each [-]; quick is the fixture rule's."
        default: [timestep, timestep_x10, particles, particles_x3, window, rate, engine, seed, ifc, stability]
        minItems: 1
        uniqueItems: true
        items:
          type: string
          enum: [timestep, timestep_x10, particles, particles_x3, window, rate, engine, seed, ifc, stability, quick]
      reference:
        type: string
        description: "Reference run [-]: affordable (the paper's dt and rate at ref_n particles, the given strains) or paper (N = 5000, 2e6 + 2e6 steps: hours on 2 cores)."
        default: affordable
        enum: [affordable, paper]
      ref_n:
        type: integer
        description: "Particles of the affordable reference [-]; 50 <= n <= 100000."
        default: 400
        minimum: 50
        maximum: 100000
      reference_seeds:
        type: array
        description: "Packings pooled into the affordable reference, the first is every lever's base [-]; the paper reference uses the first only."
        default: [1, 2]
        minItems: 1
        uniqueItems: true
        items: {type: integer, minimum: 1, maximum: 900000000}
      strain_transient:
        type: number
        description: "Shear strain before sampling [-]; 0 < strain <= 10 (paper: 0.266)."
        default: 0.25
        exclusiveMinimum: 0.0
        maximum: 10.0
      strain_sample:
        type: number
        description: "Sampled shear strain [-]; 0 < strain <= 10 (paper: 0.266)."
        default: 0.1
        exclusiveMinimum: 0.0
        maximum: 10.0
      snapshots:
        type: integer
        description: "Snapshots in the sampled window [-]; 2 <= n <= 10000 (paper: 20)."
        default: 20
        minimum: 2
        maximum: 10000
      dt_values:
        type: array
        description: "dt / t_c of the timestep lever, at the paper rate [-]; each 0 < dt/t_c <= 1 (above physics.in's dt_max_frac the driver turns the decks' guard off)."
        default: [0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
        minItems: 1
        items: {type: number, exclusiveMinimum: 0.0, maximum: 1.0}
      dt_values_fast:
        type: array
        description: "dt / t_c of the timestep_x10 lever, at engine_rate [-]; each 0 < dt/t_c <= 1."
        default: [0.005, 0.01, 0.02, 0.05]
        minItems: 1
        items: {type: number, exclusiveMinimum: 0.0, maximum: 1.0}
      particles:
        type: array
        description: "Particle counts of the particles lever, at the paper rate [-]; each 50 <= n <= 100000."
        default: [200, 400, 1000]
        minItems: 1
        items: {type: integer, minimum: 50, maximum: 100000}
      particles_fast:
        type: array
        description: "Particle counts of the particles_x3 lever, at particles_rate [-]; each 50 <= n <= 100000."
        default: [400, 1000]
        minItems: 1
        items: {type: integer, minimum: 50, maximum: 100000}
      particles_rate:
        type: number
        description: "gdot / gdot_paper of the particles_x3 lever [-]; 0 < rate <= 1000."
        default: 3
        exclusiveMinimum: 0.0
        maximum: 1000.0
      rates:
        type: array
        description: "gdot / gdot_paper of the rate lever [-]; each 0 < rate <= 1000."
        default: [1, 3, 10, 30]
        minItems: 1
        items: {type: number, exclusiveMinimum: 0.0, maximum: 1000.0}
      seeds:
        type: array
        description: "Packings of the seed lever, 1 = the reference [-]."
        default: [1, 2]
        minItems: 1
        uniqueItems: true
        items: {type: integer, minimum: 1, maximum: 900000000}
      engine_rate:
        type: number
        description: "gdot / gdot_paper of the engine and timestep_x10 levers, both engines at the same settings [-]; 0 < rate <= 1000."
        default: 10
        exclusiveMinimum: 0.0
        maximum: 1000.0
      ifc_steps:
        type: array
        description: "IFC grid steps of the ifc lever, the finest is its reference [deg]; each 0.1 <= step <= 10."
        default: [5, 2, 1, 0.5]
        minItems: 1
        items: {type: number, minimum: 0.1, maximum: 10.0}
      n_boot:
        type: integer
        description: "Bootstrap replicates of every noise floor [-]; 10 <= n_boot <= 100000."
        default: 200
        minimum: 10
        maximum: 100000
      np:
        type: integer
        description: "MPI ranks per simulation, 2 for the paper-scale reference [-]; 1 <= np <= 4096."
        default: 1
        minimum: 1
        maximum: 4096
      quick:
        type: object
        description: "The quick setting (LAMMPS shear) behind tests/fixtures/speed_accuracy/quick_vs_reference.json, compared with fixture_reference."
        default: {}
        additionalProperties: false
        properties:
          n:
            type: integer
            description: "Particles [-]; 50 <= n <= 100000."
            default: 5000
            minimum: 50
            maximum: 100000
          dt:
            type: number
            description: "dt / t_c [-]; 0 < dt/t_c <= 1."
            default: 0.02
            exclusiveMinimum: 0.0
            maximum: 1.0
          rate:
            type: number
            description: "gdot / gdot_paper [-]; 0 < rate <= 1000."
            default: 1
            exclusiveMinimum: 0.0
            maximum: 1000.0
          strain_transient:
            type: number
            description: "Shear strain before sampling [-]; 0 < strain <= 10."
            default: 0.266
            exclusiveMinimum: 0.0
            maximum: 10.0
          strain_sample:
            type: number
            description: "Sampled shear strain [-]; 0 < strain <= 10."
            default: 0.1
            exclusiveMinimum: 0.0
            maximum: 10.0
          snapshots:
            type: integer
            description: "Snapshots in the sampled window [-]; 2 <= n <= 10000."
            default: 20
            minimum: 2
            maximum: 10000
      stiffness:
        type: object
        description: >-
          The stiffness lever (benchmarks/stiffness.py, rule stiffness): each (case, engine) of runs
          at every kn_hat, made from the preset's run by inputs.physics.StiffnessLever (gamma_n ~
          sqrt(k_n): same restitution; steps_transient, steps_sample, dump_every ~ sqrt(k_n): same
          physical times and snapshot count; gdot_hat ~ 1/sqrt(k_n): same physical shear rate;
          period_tc ~ sqrt(k_n): same physical shaking period; the decks scale the preparation and
          the overlap guard, inputs/common/physics.in), compared with its run at reference_kn_hat at
          the SAME preset scale.
        default: {}
        additionalProperties: false
        properties:
          preset:
            type: string
            description: "Preset whose runs are varied (a key of presets) [-]."
            default: quick
            pattern: "^[a-z][a-z0-9_]*$"
          reference_kn_hat:
            type: number
            description: "k_n of the reference run of each (case, engine) [m g / d_p]; 1e3 <= k_n <= 1e9 (one of kn_hat)."
            default: 1.0e+6
            minimum: 1.0e+3
            maximum: 1.0e+9
          kn_hat:
            type: array
            description: "Stiffnesses of every (case, engine), the reference among them [m g / d_p]; each 1e3 <= k_n <= 1e9."
            default: [1.0e+6, 1.0e+5, 1.0e+4]
            minItems: 1
            uniqueItems: true
            items: {type: number, minimum: 1.0e+3, maximum: 1.0e+9}
          n_boot:
            type: integer
            description: "Bootstrap replicates of every noise floor [-]; 10 <= n_boot <= 100000."
            default: 200
            minimum: 10
            maximum: 100000
          runs:
            type: array
            description: "The (case, engine) pairs of the lever, in the order they are run [-]."
            default: [{case: hopper60, engine: lammps}]
            minItems: 1
            items:
              type: object
              additionalProperties: false
              required: [case, engine]
              properties:
                case:
                  type: string
                  description: "A case of the preset's run matrix [-]."
                  pattern: "^[a-z][a-z0-9_]*$"
                engine:
                  type: string
                  description: "DEM engine [-]."
                  enum: [liggghts, lammps]
                kn_hat:
                  type: array
                  description: "Stiffnesses of this pair only (default: the section's kn_hat) [m g / d_p]."
                  minItems: 1
                  uniqueItems: true
                  items: {type: number, minimum: 1.0e+3, maximum: 1.0e+9}
      fixture_reference:
        type: string
        description: "Reference of the fixture run [-]: paper (one packing at paper scale) or affordable."
        default: paper
        enum: [affordable, paper]
      out:
        type: string
        description: "Folder of the CSVs, charts and reference.json, relative to the working directory [path]."
        default: results/speed_accuracy
        minLength: 1
        pattern: "^[A-Za-z0-9_][A-Za-z0-9_.-]*(/[A-Za-z0-9_][A-Za-z0-9_.-]*)*/?$"
      work:
        type: string
        description: "Folder of the cached runs and analyses, relative to the working directory [path]."
        default: work/speed_accuracy
        minLength: 1
        pattern: "^[A-Za-z0-9_][A-Za-z0-9_.-]*(/[A-Za-z0-9_][A-Za-z0-9_.-]*)*/?$"
