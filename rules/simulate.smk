# DEM simulations: one job per (engine, case, seed), through the launcher inputs/run.py.


rule simulate:
    """One deck run.  Every deck parameter comes from config.yaml as `-var NAME VALUE`; the run is
    published atomically by inputs/run.py (a failed run lands in <out>.failed, never in <out>)."""
    input:
        deck=lambda wc: repo_file("inputs", wc.engine, f"in.{wl.scene_of(C, wc.case)}"),
        physics=repo_file("inputs", "common", "physics.in"),
        launcher=repo_file("inputs", "run.py"),
    output:
        sim=directory(f"{R}/sim/{{engine}}/{{case}}/seed{{seed}}"),
    params:
        scene=lambda wc: wl.scene_of(C, wc.case),
        deck_vars=lambda wc: wl.var_args(C, wc.engine, wc.case, wc.seed, repo_file("inputs")),
    threads: lambda wc: C["resources"][wc.engine]["tasks"]
    resources:
        tasks=lambda wc: C["resources"][wc.engine]["tasks"],
        mpi=lambda wc: wl.launcher(C, wc.engine),
        runtime=lambda wc: C["resources"][wc.engine]["runtime"],
        mem_mb=lambda wc: C["resources"][wc.engine]["mem_mb"],
    log:
        f"{R}/logs/simulate/{{engine}}/{{case}}/seed{{seed}}.log",
    benchmark:
        f"{R}/benchmarks/simulate/{{engine}}/{{case}}/seed{{seed}}.tsv"
    conda:
        SOFTWARE
    shell:
        # launched as `{resources.mpi} -n {resources.tasks} <engine>` by run.py, one thread per rank
        # (snakemake would export OMP_NUM_THREADS={threads}); the engine's thermo lines stream to the
        # terminal (progress) and to the log
        "export OMP_NUM_THREADS=1; rm -rf {output.sim}.tmp-* {output.sim}.failed;"
        " python {input.launcher} --engine {wildcards.engine} --scene {params.scene} --out {output.sim}"
        " --launcher '{resources.mpi}' --np {resources.tasks} {params.deck_vars} 2>&1 | tee {log}"
