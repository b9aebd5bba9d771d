# Post-processing: per-particle stress, beta/A/delta/alpha per contact, CDFs (postproc analyse),
# and the comparison of every case with the IFC model (the paper's Fig. 4, postproc compare).


rule analyse:
    """Per-particle and per-contact statistics of one simulation, CDFs with bootstrap bands."""
    input:
        sim=rules.simulate.output.sim,
        ifc=rules.ifc.output.distributions,
        publish=repo_file("rules", "scripts", "publish.py"),
        runner=repo_file("rules", "scripts", "analyse_sim.py"),
    output:
        particles=f"{R}/analysis/{{engine}}/{{case}}/seed{{seed}}/particles.parquet",
        contacts=f"{R}/analysis/{{engine}}/{{case}}/seed{{seed}}/contacts.parquet",
        cdfs=f"{R}/analysis/{{engine}}/{{case}}/seed{{seed}}/cdfs.csv",
        summary=f"{R}/analysis/{{engine}}/{{case}}/seed{{seed}}/summary.json",
    params:
        dim=C["analysis"]["dim"],
        alpha_max=C["analysis"]["alpha_max"],
        n_boot=C["analysis"]["n_boot"],
        mu=C["physics"]["mu"],
        convention=" ".join(wl.convention_args(C, C["analysis"]["convention"])),
        label="{case}-{engine}-s{seed}",
        scratch=lambda wc, output: os.path.join(os.path.dirname(output.summary), ".scratch"),
    log:
        f"{R}/logs/analyse/{{engine}}/{{case}}/seed{{seed}}.log",
    benchmark:
        f"{R}/benchmarks/analyse/{{engine}}/{{case}}/seed{{seed}}.tsv"
    conda:
        SOFTWARE
    shell:
        "python {input.publish} --scratch {params.scratch}"
        " --put particles.parquet {output.particles} --put contacts.parquet {output.contacts}"
        " --put cdfs.csv {output.cdfs} --put summary.json {output.summary}"
        " -- python {input.runner} {input.sim}"
        " --layout {wildcards.engine} --dim {params.dim} --alpha-max {params.alpha_max}"
        " --mu {params.mu} --n-boot {params.n_boot} --ifc {input.ifc} {params.convention}"
        " --case {params.label} --out {{scratch}} 2>&1 | tee {log}"


rule compare:
    """The paper's Fig. 4(b)-(f): every case and engine against the IFC model, with a KS / alpha50 table."""
    input:
        cdfs=all_analyses("cdfs.csv"),
        summaries=all_analyses("summary.json"),
        ifc=rules.ifc.output.distributions,
        publish=repo_file("rules", "scripts", "publish.py"),
    output:
        fig4=report(f"{R}/compare/fig4.png", caption="report/fig4.rst", category="Fig. 4"),
        table=report(f"{R}/compare/table.csv", caption="report/table.rst", category="Fig. 4"),
    params:
        analyses=lambda wc, input: " ".join(os.path.dirname(p) for p in input.cdfs),
        labels=" ".join(f"{c}/{e}/s{s}" for e, c, s in wl.runs(C)),
        scratch=lambda wc, output: os.path.join(os.path.dirname(output.fig4), ".scratch"),
    log:
        f"{R}/logs/compare.log",
    benchmark:
        f"{R}/benchmarks/compare.tsv"
    conda:
        SOFTWARE
    shell:
        "python {input.publish} --scratch {params.scratch}"
        " --put fig4.png {output.fig4} --put table.csv {output.table}"
        " -- python -m postproc compare --analyses {params.analyses} --labels {params.labels}"
        " --ifc {input.ifc} --out {{scratch}}/fig4.png --table {{scratch}}/table.csv 2>&1 | tee {log}"
