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
      convention: authors_chains # the main analysis (Fig. 4, parquet tables, the report's lead): the paper's tool
      conventions:               # named analysis conventions (postproc analyse options)
        symmetric:     {tensor: symmetric, sigma1: in-plane,
                        why: "principal axes of the symmetric part: the paper's sigma 'is thus symmetric'; A of the 2D tensor"}
        authors:       {tensor: unsymmetrised, sigma1: 3d, lever: overlap,
                        why: "the authors' Force Chain Finder in a monolayer: unsymmetrised tensor, sigma1 the largest of the 3x3 eigenvalues (0 out of plane), lever (R - delta/2) n"}
        unsymmetrised: {tensor: unsymmetrised, sigma1: in-plane,
                        why: "the tool's unsymmetrised axes with the in-plane sigma1: separates the axis convention from the sigma1 rule"}
        symmetric_3d:  {tensor: symmetric, sigma1: 3d,
                        why: "symmetric axes with the tool's sigma1 rule: separates the sigma1 rule from the axis convention"}
        authors_chains: {tensor: unsymmetrised, sigma1: 3d, lever: overlap, min_contacts: 1, sample: chains,
                        why: "the authors' tool as the paper ran it: statistics over the chain members at alpha_max 90 (every grain with a compressive minor stress in a cluster of >= 3, one contact allowed)"}
        authors_contacts3: {tensor: unsymmetrised, sigma1: 3d, lever: overlap, min_contacts: 3,
                        why: "the authors' tensor and sigma1 rule on the grains with at least 3 loaded contacts"}
        contacts3:     {tensor: symmetric, sigma1: in-plane, min_contacts: 3,
                        why: "stressed = at least 3 loaded contacts (the IFC model's three forces) instead of 2"}
        pile:          {tensor: symmetric, sigma1: in-plane, pile_phi: 0.7, scenes: [hopper],
                        why: "the dense pile only (height-binned area fraction >= 0.7 from the outlet up) instead of the whole funnel"}
    fidelity:              # snakemake fidelity -> <results_dir>/fidelity/statements.csv
      conventions: [authors_chains, symmetric, authors, unsymmetrised, symmetric_3d, contacts3, authors_contacts3, pile]
      lever_conventions: [authors_chains, symmetric, contacts3]
      levers:              # each a case of the matrix with one setting changed
        hopper60_mu02: {family: friction, base: hopper60, scene: hopper, vars: {psi: 60.0}, physics: {mu: 0.2},
                        why: "does the p(alpha) peak follow atan(mu)? (mu 0.2: atan 11.3 deg)"}
        # LAMMPS only: the LIGGGHTS hopper at mu 1.0 (seed 1) lost a grain at step 1.18e5 and its guard stopped it
        hopper60_mu10: {family: friction, base: hopper60, scene: hopper, vars: {psi: 60.0}, physics: {mu: 1.0},
                        engines: [lammps], why: "does the p(alpha) peak follow atan(mu)? (mu 1.0: atan 45 deg)"}
        hopper60_full: {family: fill, base: hopper60, scene: hopper, engines: [lammps],
                        # flight_frac 0.10: the outlet stream's seeding strip holds fewer than 12 % of 8000 grains
                        vars: {psi: 60.0, n_particles: 8000, engine_vars: {lammps: {flight_frac: 0.10}}},
                        why: "a funnel filled to its wall tops (8000 grains) against 5000"}
        shear_mu02:    {family: friction, base: shear, scene: shear, physics: {mu: 0.2}, engines: [lammps],
                        why: "does the p(alpha) peak follow atan(mu) in the shear? (mu 0.2)"}
        shear_mu10:    {family: friction, base: shear, scene: shear, physics: {mu: 1.0}, engines: [lammps],
                        why: "does the p(alpha) peak follow atan(mu) in the shear? (mu 1.0)"}
        shear_phi080:  {family: packing, base: shear, scene: shear, vars: {phi: 0.80}, engines: [lammps],
                        why: "a flowing shear below jamming: is tensile sigma1 common there?"}
        shear_phi081:  {family: packing, base: shear, scene: shear, vars: {phi: 0.81}, engines: [lammps],
                        why: "a shear just below jamming (phi_J ~ 0.816 here)"}
    resources:
      # one rank per simulation, `--cores` simulations side by side: on 2 cores a batch of two finished 1.8x
      # (LAMMPS) / 3.8x (LIGGGHTS) sooner than two-rank runs in turn (benchmarks/results/schedule.json); clusters:
      # profiles/slurm
      liggghts: {tasks: 1, mpi: auto, runtime: 1440, mem_mb: 2000}
      lammps:   {tasks: 1, mpi: auto, runtime: 1440, mem_mb: 2000}

  quick:                   # chosen by the speed-accuracy study (README "Speed against accuracy"):
    results_dir: results/quick   # every LAMMPS case checked at paper scale (tests/test_quick_preset*.py)
    ifc: {step: 2.0}       # KS <= 0.008 against 0.5 deg
    physics: {dt_frac: 0.02}     # the only dt lever inside the bootstrap floor; e within 1.1 % of theory
    scenes:
      # hoppers and shaken hopper: the paper's N and geometry at dt 0.02 t_c, 1.2e5 + 2e5 steps (21 snapshots),
      # each LAMMPS case checked against its PAPER-SCALE run (N 5000, dt 0.01 t_c, 4e5 + 4e5 steps; funnel-only
      # analysis) by benchmarks/preset_check.py, two-sample block-bootstrap floors; KS in P(A) / P(delta) / P(alpha):
      #   psi 60: 361 against 694 CPU s, 0.018 / 0.010 / 0.015, floors 0.019 / 0.016 / 0.017 (inside)
      #   psi 45: 310 against 714 CPU s, 0.012 / 0.005 / 0.006, floors 0.020 / 0.013 / 0.015 (inside)
      #   psi 30 needs a longer sample (cases.hopper30 below): 1.2e5 + 4e5 steps, dump_every 20000 (21 snapshots):
      #   466 against 740 CPU s, 0.013 / 0.005 / 0.008, floors 0.014 / 0.013 / 0.014 (inside; A with little margin).
      #   With the psi 60 settings (340 CPU s) A and alpha were outside (0.018 / 0.009 / 0.016 against 0.014 /
      #   0.014 / 0.014); a 2e5-step transient (428 CPU s) was no better; dt 0.01 t_c over the quick's physical
      #   time (2.4e5 + 4e5 steps, 506 CPU s) was inside too (0.009 / 0.006 / 0.010), but dearer
      #   shaken (amplitude 8, psi 60; 6.25 periods sampled as at paper scale): 256 against 556 CPU s,
      #   0.016 / 0.013 / 0.012, floors 0.053 / 0.042 / 0.050 (inside)
      # (tests/test_quick_preset_hopper.py; README "Speed against accuracy").  Cheaper candidates for psi 60 were
      # outside: 6e4 + 1e5 steps; N 1000 in the geometry scaled by sqrt(1000/5000) (more collisional).
      hopper: {n_particles: 5000, wall_length: 90.0, opening: 30.0,
               steps_transient: 120000, steps_sample: 200000, dump_every: 10000}
      shaken: {n_particles: 5000, wall_length: 90.0, opening: 30.0, amplitude: 8.0,
               steps_transient: 120000, steps_sample: 200000, dump_every: 10000}
      # shear: the paper's N and rate at dt 0.02 t_c, strain 0.266 + 0.1 (the transient ended by the steady-state
      # test), 20 snapshots; checked against the PAPER-SCALE runs of both engines, band = max(floor, seed scatter)
      # (tests/test_quick_preset.py; numbers in README "Speed against accuracy", made from the fixtures).
      # N 1000 and N 2000 with the same strains were outside (README "Speed against accuracy").
      # Under the main convention LAMMPS's P(alpha) is outside at dt 0.02 t_c in every case (README, same section)
      shear:  {n_particles: 5000, steps_compress: 25000, steps_relax: 5000,
               steps_transient: 1014120, steps_sample: 375600, dump_every: 18780}
    cases:
      hopper30: {vars: {steps_sample: 400000, dump_every: 20000}}   # see the psi 30 line above
    resources:
      liggghts: {runtime: 120}
      lammps: {runtime: 120}

  tiny:                    # for the tests: a few hundred particles, a few thousand steps, seconds per job
    results_dir: results/tiny
    ifc: {step: 5.0}
    analysis: {n_boot: 50}
    fidelity:
      conventions: [authors_chains, symmetric, pile]
      lever_conventions: [authors_chains]
      levers: {hopper60_full: {vars: {n_particles: 450}}}   # the fill lever at tiny scale
    scenes:
      hopper: {n_particles: 300, wall_length: 30.0, opening: 10.0, steps_transient: 4000, steps_sample: 2000, dump_every: 1000,
               engine_vars: {liggghts: {steps_fill: 4000}, lammps: {steps_grow: 8000, steps_settle: 4000}}}
      shaken: {n_particles: 300, wall_length: 30.0, opening: 10.0, amplitude: 2.0, steps_transient: 4000, steps_sample: 2000, dump_every: 1000,
               engine_vars: {liggghts: {steps_fill: 4000}, lammps: {steps_grow: 8000, steps_settle: 4000}}}
      shear:  {n_particles: 300, gdot_hat: 8.23e-4, steps_compress: 20000, steps_relax: 1000, steps_transient: 2000, steps_sample: 2000, dump_every: 1000}
    resources:
      liggghts: {tasks: 1, runtime: 10}
      lammps: {tasks: 1, runtime: 10}

# Speed against accuracy (rules/speed_accuracy.smk; keys and defaults: rules/schemas/config.schema.yaml
# $defs/speed_accuracy).  stiffness: the stiffness lever (benchmarks/stiffness.py, rule stiffness), one run per
# (case, engine) and k_n; the other settings follow k_n through inputs.physics.StiffnessLever (gamma_n, the
# sampled steps and dump interval, gdot_hat, period_tc) and the decks (preparation steps, overlap guard).
speed_accuracy:
  stiffness:
    preset: quick
    reference_kn_hat: 1.0e+6
    kn_hat: [1.0e+6, 1.0e+5, 1.0e+4]
    runs:
      - {case: hopper60, engine: lammps, kn_hat: [1.0e+6, 3.0e+5, 1.0e+5, 1.0e+4]}   # + 3e5: where the hopper leaves the floor
      - {case: hopper60, engine: liggghts}
      - {case: shear, engine: lammps, kn_hat: [1.0e+6, 3.0e+5, 1.0e+5, 1.0e+4]}
      - {case: shear, engine: liggghts}
      - {case: shaken, engine: lammps}
      - {case: shaken, engine: liggghts}
