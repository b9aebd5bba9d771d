# Per simulation: the independent contact check, a picture of the scene (the paper's Fig. 4(a)) and, for
# the hoppers, the height profile with the flow diagnostics (postproc.contact_check, postproc.pictures,
# postproc.flow).


rule contact_check:
    """Every overlapping pair of the positions is in the engine's pair dump and every dumped pair overlaps,
    with the same branch vectors (float64 KD-tree over the periodic images); a mismatch fails, naming the pair."""
    input:
        sim=rules.simulate.output.sim,
    output:
        check=f"{R}/analysis/{{engine}}/{{case}}/seed{{seed}}/contact_check.json",
    log:
        f"{R}/logs/contact_check/{{engine}}/{{case}}/seed{{seed}}.log",
    benchmark:
        f"{R}/benchmarks/contact_check/{{engine}}/{{case}}/seed{{seed}}.tsv"
    conda:
        SOFTWARE
    shell:
        "python -m postproc.contact_check {input.sim} --out {output.check} 2>&1 | tee {log}"


rule scene_picture:
    """The last snapshot of one run: grains to scale coloured by |sigma_2|, walls, periodic boundaries
    dashed, force-chain contacts with width proportional to f_n."""
    input:
        sim=rules.simulate.output.sim,
        particles=rules.analyse.output.particles,
        contacts=rules.analyse.output.contacts,
        check=rules.contact_check.output.check,
        script=repo_file("rules", "scripts", "pictures.py"),
    output:
        scene=report(
            f"{R}/pictures/{{engine}}/{{case}}/seed{{seed}}/scene.png",
            caption="report/scene.rst",
            category="Scenes (Fig. 4(a))",
            subcategory="{case}",
            labels={"case": "{case}", "engine": "{engine}", "seed": "{seed}"},
        ),
    log:
        f"{R}/logs/pictures/{{engine}}/{{case}}/seed{{seed}}.scene.log",
    benchmark:
        f"{R}/benchmarks/pictures/{{engine}}/{{case}}/seed{{seed}}.scene.tsv"
    conda:
        SOFTWARE
    params:
        analysis=lambda wc, input: os.path.dirname(input.particles),
    shell:
        "python {input.script} scene {input.sim} {params.analysis} --out {output.scene} > {log} 2>&1"


rule flow_profile:
    """A hopper's height profile (area fraction, speed, contacts per grain) with the analysis window, and
    the flow diagnostics over the atoms trajectory (grains in the funnel, outflow, steadiness)."""
    input:
        sim=rules.simulate.output.sim,
        script=repo_file("rules", "scripts", "pictures.py"),
    output:
        profile=report(
            f"{R}/pictures/{{engine}}/{{case}}/seed{{seed}}/profile.png",
            caption="report/profile.rst",
            category="Hopper profiles",
            subcategory="{case}",
            labels={"case": "{case}", "engine": "{engine}", "seed": "{seed}"},
        ),
        table=f"{R}/pictures/{{engine}}/{{case}}/seed{{seed}}/profile.csv",
        flow=f"{R}/pictures/{{engine}}/{{case}}/seed{{seed}}/flow.json",
    log:
        f"{R}/logs/pictures/{{engine}}/{{case}}/seed{{seed}}.profile.log",
    benchmark:
        f"{R}/benchmarks/pictures/{{engine}}/{{case}}/seed{{seed}}.profile.tsv"
    conda:
        SOFTWARE
    shell:
        "python {input.script} profile {input.sim} --out {output.profile} --table {output.table}"
        " --json {output.flow} > {log} 2>&1"


rule pictures:
    """Every scene picture and hopper profile of the run matrix."""
    input:
        wl.pictures(C, R),
