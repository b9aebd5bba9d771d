# ============================================================================
#  config.yaml -- every parameter of the reproduction, as data.
#
#  Pick a preset with   snakemake --config preset=quick      (default: paper)
#  Every key, its unit, default and allowed range is in rules/schemas/config.schema.yaml;
#  the workflow refuses an invalid value before any job runs, naming the key.
#
#  Presets: `paper` is written out in full.  `quick` and `tiny` list only what they change;
#  they are deep-merged on top of `paper` (a mapping merges key by key, a list or a value
#  replaces the paper's).  Deck parameters (physics, scenes.*, cases.*.vars) reach the decks
#  unchanged as `-var NAME VALUE`: a key here IS the deck's variable name.
#  Units: d_p = 1 (diameter), m = 1 (mass of a d_p sphere), g = 1; times in sqrt(d_p/g)
#  unless a key says "steps" or "t_c".
# ============================================================================
preset: paper

presets:
  paper:
    results_dir: results
    engines: [liggghts, lammps]
    seeds: [1]
    ifc:
      step: 1.0            # grid step of theta2, theta3 [deg]
      sampling: nodes      # nodes | centred
    physics:               # -> inputs/common/physics.in
      kn_hat: 1.0e+6        # k_n [m g / d_p]
      gn_hat: 317.0        # gamma_n [m sqrt(g/d_p)]
      mu: 0.5              # Coulomb friction [-]
      dt_frac: 0.01        # dt / t_c [-]
      allow_large_timestep: false
    scenes:                # defaults of each deck; a case may override any of them
      hopper:
        n_particles: 5000
        psi: 60.0          # wall inclination [deg]
        wall_length: 90.0  # [d_p]
        opening: 30.0      # [d_p]
        steps_transient: 400000
        steps_sample: 400000
        dump_every: 20000
      shaken:
        n_particles: 5000
        psi: 60.0
        wall_length: 90.0
        opening: 30.0
        amplitude: 8.0     # [d_p]
        period_tc: 640.0   # [t_c]
        overlap_max: 0.1   # [d_p] guard limit (decks: 0.05): the walls reach 2 pi A/T = 35 sqrt(g d_p)
        steps_transient: 400000
        steps_sample: 400000
        dump_every: 20000
      shear:
        n_particles: 5000
        phi: 0.82          # area fraction [-]
        gdot_hat: 8.23e-6  # gdot / (k_n/(rho d_p^3))^(1/2) [-]
        steps_compress: 50000
        steps_relax: 10000
        steps_transient: 2000000
        steps_sample: 2000000
        dump_every: 100000
    cases:                 # the run matrix: case x engine x seed
      hopper30: {scene: hopper, vars: {psi: 30.0}}
      hopper45: {scene: hopper, vars: {psi: 45.0}}
      hopper60: {scene: hopper, vars: {psi: 60.0}}
      shaken:   {scene: shaken}
      shear:    {scene: shear}
    analysis:
      alpha_max: 90.0      # force-chain threshold [deg]; 90 keeps every contact (paper Fig. 4)
      dim: 2
      n_boot: 200          # bootstrap replicas for the 95 % bands
    resources:
      liggghts: {tasks: 2, mpi: auto, runtime: 1440, mem_mb: 2000}
      lammps:   {tasks: 2, mpi: auto, runtime: 1440, mem_mb: 2000}

  quick:                   # chosen by the speed-accuracy study (README "Speed against accuracy"):
    results_dir: results/quick   # shear and hopper psi 60 checked at paper scale (tests/test_quick_preset*.py)
    ifc: {step: 2.0}       # KS <= 0.008 against 0.5 deg
    physics: {dt_frac: 0.02}     # the only dt lever inside the bootstrap floor; e within 1.1 % of theory
    scenes:
      # hoppers: checked against the PAPER-SCALE LAMMPS hopper psi 60 (N 5000, dt 0.01 t_c, 4e5 + 4e5 steps,
      # 680 CPU s): the paper's N and geometry at dt 0.02 t_c, 1.2e5 + 2e5 steps, 21 snapshots, 325 CPU s
      # (2.1x cheaper); KS 0.020 / 0.015 / 0.014 in P(A) / P(delta) / P(alpha) against floors 0.022 / 0.016 /
      # 0.018: inside (tests/test_quick_preset_hopper.py).  Cheaper candidates were outside: 6e4 + 1e5 steps
      # (186 CPU s) KS 0.026 / 0.023 / 0.026; N 1000 in the geometry scaled by sqrt(1000/5000) (56 CPU s,
      # more collisional: Z 0.6 in the pile against 1.2) KS 0.049 / 0.052 / 0.057 against floors 0.049 /
      # 0.048 / 0.051 (README "Speed against accuracy").  LIGGGHTS hopper psi 60 against its paper-scale
      # run (1003 CPU s): 464 CPU s, KS 0.010 / 0.003 / 0.004 against 0.021 / 0.015 / 0.017 (inside).
      # psi 30 / 45 use the same settings, unchecked.  Shaken: the same settings, amplitude 8 (6.25 periods sampled, as the
      # paper preset's 4e5 steps at dt 0.01 t_c); LAMMPS against its paper-scale run (658 CPU s): 271 CPU s,
      # KS 0.008 / 0.011 / 0.017 against floors 0.044 / 0.040 / 0.043 (README: neither shaken deck is the
      # paper's agitated scene).
      hopper: {n_particles: 5000, wall_length: 90.0, opening: 30.0,
               steps_transient: 120000, steps_sample: 200000, dump_every: 10000}
      shaken: {n_particles: 5000, wall_length: 90.0, opening: 30.0, amplitude: 8.0,
               steps_transient: 120000, steps_sample: 200000, dump_every: 10000}
      # shear: checked against the PAPER-SCALE run (N 5000, dt 0.01 t_c, strain 0.266 + 0.266, 2321 CPU s):
      # N 1000 at the paper's rate, dt 0.02 t_c, strain 0.266 + 0.1, 20 snapshots, 143 CPU s (16x cheaper);
      # KS 0.063 / 0.052 / 0.048 in P(A) / P(delta) / P(alpha) against floors 0.075 / 0.029 / 0.058:
      # A and alpha inside, delta 1.8x outside (README "Speed against accuracy"; tests/test_quick_preset.py)
      shear:  {n_particles: 1000, steps_compress: 25000, steps_relax: 5000,
               steps_transient: 1014120, steps_sample: 375600, dump_every: 18780}
    resources:
      liggghts: {runtime: 120}
      lammps: {runtime: 120}

  tiny:                    # for the tests: a few hundred particles, a few thousand steps, seconds per job
    results_dir: results/tiny
    ifc: {step: 5.0}
    analysis: {n_boot: 50}
    scenes:
      hopper: {n_particles: 300, wall_length: 30.0, opening: 10.0, steps_transient: 4000, steps_sample: 2000, dump_every: 1000,
               engine_vars: {liggghts: {steps_fill: 4000}, lammps: {steps_grow: 8000, steps_settle: 4000}}}
      shaken: {n_particles: 300, wall_length: 30.0, opening: 10.0, amplitude: 2.0, steps_transient: 4000, steps_sample: 2000, dump_every: 1000,
               engine_vars: {liggghts: {steps_fill: 4000}, lammps: {steps_grow: 8000, steps_settle: 4000}}}
      shear:  {n_particles: 300, gdot_hat: 8.23e-4, steps_compress: 20000, steps_relax: 1000, steps_transient: 2000, steps_sample: 2000, dump_every: 1000}
    resources:
      liggghts: {tasks: 1, runtime: 10}
      lammps: {tasks: 1, runtime: 10}
