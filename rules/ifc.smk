# The Isolated Frictionless Cluster model: distributions and the paper's Figs. 2 and 3.


rule ifc:
    """IFC statistics on a grid of step `ifc.step` (deg): p(beta), p(A), p(delta), p(alpha) for the
    four constraint sets, summary numbers, Fig. 2 and Fig. 3."""
    input:
        code=repo_file("ifc", "__main__.py"),
        publish=repo_file("rules", "scripts", "publish.py"),
    output:
        distributions=f"{R}/ifc/distributions.csv",
        summary=f"{R}/ifc/summary.json",
        fig2=report(f"{R}/ifc/fig2.png", caption="report/fig2.rst", category="IFC model"),
        fig3=report(f"{R}/ifc/fig3.png", caption="report/fig3.rst", category="IFC model"),
    params:
        step=C["ifc"]["step"],
        sampling=C["ifc"]["sampling"],
        scratch=lambda wc, output: os.path.join(os.path.dirname(output.summary), ".scratch"),
    log:
        f"{R}/logs/ifc.log",
    benchmark:
        f"{R}/benchmarks/ifc.tsv"
    conda:
        SOFTWARE
    shell:
        "python {input.publish} --scratch {params.scratch}"
        " --put distributions.csv {output.distributions} --put summary.json {output.summary}"
        " --put fig2.png {output.fig2} --put fig3.png {output.fig3}"
        " -- python -m ifc --step {params.step} --sampling {params.sampling} --out {{scratch}}"
        " 2>&1 | tee {log}"
