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
    log:
        f"{R}/logs/analyse/{{engine}}/{{case}}/seed{{seed}}.log",
    benchmark:
        f"{R}/benchmarks/analyse/{{engine}}/{{case}}/seed{{seed}}.tsv"
    conda:
        SOFTWARE
    params:
        options=lambda wc: wl.analyse_options(C, wc),
    run:
        wl.run_logged(wl.analyse_command(input, output, params), log[0], echo=True)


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
    log:
        f"{R}/logs/compare.log",
    benchmark:
        f"{R}/benchmarks/compare.tsv"
    conda:
        SOFTWARE
    params:
        labels=wl.compare_labels(C),
    run:
        wl.run_logged(wl.compare_command(input, output, params), log[0], echo=True)
