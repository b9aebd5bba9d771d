# The paper's statements against the reproduction: every run analysed under several conventions
# (no re-simulation), the lever runs, and a verdict per statement (postproc/fidelity.py).
#
#   snakemake --cores 2 fidelity --config preset=quick    # -> results/quick/fidelity/statements.csv


rule analyse_convention:
    """One run analysed under one named convention of analysis.conventions (cdfs.csv, summary.json)."""
    input:
        sim=rules.simulate.output.sim,
        ifc=rules.ifc.output.distributions,
        publish=repo_file("rules", "scripts", "publish.py"),
        runner=repo_file("rules", "scripts", "analyse_sim.py"),
    output:
        cdfs=f"{R}/fidelity/analysis/{{convention}}/{{engine}}/{{case}}/seed{{seed}}/cdfs.csv",
        summary=f"{R}/fidelity/analysis/{{convention}}/{{engine}}/{{case}}/seed{{seed}}/summary.json",
    log:
        f"{R}/logs/fidelity/{{convention}}/{{engine}}/{{case}}/seed{{seed}}.log",
    benchmark:
        f"{R}/benchmarks/fidelity/{{convention}}/{{engine}}/{{case}}/seed{{seed}}.tsv"
    conda:
        SOFTWARE
    params:
        # declared, so that a changed convention in config.yaml reruns its analyses
        options=lambda wc: wl.convention_args(C, wc.convention),
    run:
        wl.run_logged(wl.convention_command(C, input, output, params, wildcards), log[0])


rule fidelity:
    """results/fidelity/: statements.csv (a verdict per statement of the paper), values.csv (every
    number behind it, with 95 % intervals) and statements.md (the report's section)."""
    input:
        summaries=[fidelity_file("summary.json", *run) for run in wl.fidelity_analyses(C)],
        cdfs=[fidelity_file("cdfs.csv", *run) for run in wl.fidelity_analyses(C)],
        sims=[sim_dir(e, c, s) for e, c, s in wl.runs(C) + wl.lever_runs(C)],
        ifc_summary=rules.ifc.output.summary,
        ifc_distributions=rules.ifc.output.distributions,
    output:
        statements=report(f"{R}/fidelity/statements.csv", caption="report/statements.rst", category="Fidelity"),
        values=f"{R}/fidelity/values.csv",
        section=f"{R}/fidelity/statements.md",
        record=f"{R}/fidelity/run.json",
    log:
        f"{R}/logs/fidelity.log",
    benchmark:
        f"{R}/benchmarks/fidelity.tsv"
    conda:
        SOFTWARE
    params:
        study=wl.fidelity_study(C),
        preset=PRESET,
    script:
        "scripts/fidelity.py"
