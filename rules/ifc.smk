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
    log:
        f"{R}/logs/ifc.log",
    benchmark:
        f"{R}/benchmarks/ifc.tsv"
    conda:
        SOFTWARE
    params:
        step=C["ifc"]["step"],
        sampling=C["ifc"]["sampling"],
    run:
        wl.run_logged(wl.ifc_command(input, output, params), log[0], echo=True)
