# DEM simulations: one job per (engine, case, seed), through the launcher inputs/run.py.


rule simulate:
    """One deck run.  Every deck parameter comes from config.yaml as `-var NAME VALUE`; the run is
    published atomically by inputs/run.py (a failed run lands in <out>.failed, never in <out>).
    The job's threads (resources.<engine>.tasks, capped by snakemake at --cores) are its MPI ranks."""
    input:
        deck=lambda wc: repo_file("inputs", wc.engine, f"in.{wl.scene_of(C, wc.case)}"),
        physics=repo_file("inputs", "common", "physics.in"),
        launcher=repo_file("inputs", "run.py"),
    output:
        sim=directory(f"{R}/sim/{{engine}}/{{case}}/seed{{seed}}"),
    log:
        f"{R}/logs/simulate/{{engine}}/{{case}}/seed{{seed}}.log",
    benchmark:
        f"{R}/benchmarks/simulate/{{engine}}/{{case}}/seed{{seed}}.tsv"
    conda:
        SOFTWARE
    threads: lambda wc: C["resources"][wc.engine]["tasks"]
    resources:
        tasks=lambda wc: C["resources"][wc.engine]["tasks"],
        mpi=lambda wc: wl.launcher(C, wc.engine),
        runtime=lambda wc: C["resources"][wc.engine]["runtime"],
        mem_mb=lambda wc: C["resources"][wc.engine]["mem_mb"],
    params:
        engine=lambda wc: wc.engine,
        scene=lambda wc: wl.scene_of(C, wc.case),
        deck_vars=lambda wc: wl.var_args(C, wc.engine, wc.case, wc.seed),
        launcher=lambda wc: wl.launcher(C, wc.engine),
    run:
        # run.py as an argument list (no shell), `threads` ranks (capped at --cores), one thread per rank
        wl.run_logged(wl.simulate_command(input, output, params, threads), log[0], echo=True, env=wl.ENGINE_ENV)
