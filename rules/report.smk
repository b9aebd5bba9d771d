# The report: every figure, and each number the paper states next to the reproduced one.


rule report:
    """results/report.md: figures (IFC Figs. 2-3, Fig. 4) and the table paper-vs-reproduced with 95 % bands."""
    input:
        ifc_summary=rules.ifc.output.summary,
        ifc_distributions=rules.ifc.output.distributions,
        fig2=rules.ifc.output.fig2,
        fig3=rules.ifc.output.fig3,
        fig4=rules.compare.output.fig4,
        table=rules.compare.output.table,
        summaries=all_analyses("summary.json"),
        beside=[fidelity_file("summary.json", *run) for run in wl.fidelity_analyses(C) if run[0] == wl.report_beside(C)],
        sims=all_sims(),
        fidelity=rules.fidelity.output.section,
        pictures=wl.pictures(C, R),
        contact_checks=all_analyses("contact_check.json"),
    output:
        report=report(f"{R}/report.md", caption="report/report_md.rst", category="Report"),
    log:
        f"{R}/logs/report.log",
    benchmark:
        f"{R}/benchmarks/report.tsv"
    conda:
        SOFTWARE
    params:
        results=lambda wc, output: os.path.dirname(output.report),
        preset=PRESET,
        settings=wl.report_settings(C),
        beside=wl.report_beside(C),
    script:
        "scripts/report.py"
