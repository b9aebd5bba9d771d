# Speed against accuracy: one chart + CSV per lever, and the fixture that holds the `quick`
# preset honest.  Self-contained: include it from the Snakefile (`include: "rules/speed_accuracy.smk"`);
# it reads only the optional top-level `speed_accuracy:` section of config.yaml (defaults below).
#
#   snakemake --cores 2 speed_accuracy                # the affordable reference (NOT paper scale)
#   snakemake --cores 2 speed_accuracy --config 'speed_accuracy={"reference": "paper", "np": 2}'   # paper scale
#   snakemake --cores 2 speed_accuracy_fixture        # regenerate tests/fixtures/speed_accuracy/*.json
#
# Every simulation runs through inputs/run.py and every analysis through postproc (cached under
# speed_accuracy.work, so a re-run only runs what is new).  Outputs are written by the driver under
# temporary names and renamed (os.replace), so a killed job leaves no complete-looking file.
# Parameters and helper functions: rules/speed_accuracy_lib.smk (included just before this file).


rule speed_accuracy:
    """Cost (CPU s) against accuracy (KS of P(A), P(delta), P(alpha) to the reference, bootstrap
    noise floor) for each lever: results/speed_accuracy/<lever>.csv and <lever>.png."""
    input:
        driver=_sa_os.path.join(_SA_ROOT, "benchmarks", "speed_accuracy.py"),
        launcher=_sa_os.path.join(_SA_ROOT, "inputs", "run.py"),
    output:
        csv=[f"{_SA_OUT}/{lv}.csv" for lv in SA["levers"]],
        png=[f"{_SA_OUT}/{lv}.png" for lv in SA["levers"]],
    log:
        f"{_SA_OUT}/logs/speed_accuracy.log",
    benchmark:
        f"{_SA_OUT}/logs/speed_accuracy.tsv"
    conda:
        "envs/pipeline.yaml"
    threads: int(SA["np"])
    params:
        args=_sa_args(),
    run:
        _sa_run([input.driver, *params.args], log[0])


rule speed_accuracy_fixture:
    """The small JSON behind tests/test_quick_preset.py: the reference's summary numbers and the
    validated quick settings with their measured KS distances (command stored inside)."""
    input:
        driver=_sa_os.path.join(_SA_ROOT, "benchmarks", "speed_accuracy.py"),
    output:
        _sa_os.path.join(_SA_ROOT, "tests", "fixtures", "speed_accuracy", "quick_vs_reference.json"),
    log:
        f"{_SA_OUT}/logs/speed_accuracy_fixture.log",
    benchmark:
        f"{_SA_OUT}/logs/speed_accuracy_fixture.tsv"
    conda:
        "envs/pipeline.yaml"
    threads: 1
    params:
        args=_sa_fixture_args(),
    run:
        _sa_run([input.driver, "--levers", "quick", *params.args, "--fixture", output[0]], log[0])


rule stiffness:
    """The stiffness lever (config.yaml speed_accuracy.stiffness): each (case, engine) at every k_n,
    KS of P(A), P(delta), P(alpha) to its k_n = 1e6 run at the same preset scale against the
    two-sample floor, with CPU s, the stiffness number kappa and the overlaps (benchmarks/stiffness.py;
    the committed copy of the table is benchmarks/results/stiffness.csv)."""
    input:
        driver=_sa_os.path.join(_SA_ROOT, "benchmarks", "stiffness.py"),
        launcher=_sa_os.path.join(_SA_ROOT, "inputs", "run.py"),
    output:
        csv=f"{_SA_OUT}/stiffness.csv",
        png=f"{_SA_OUT}/stiffness.png",
    log:
        f"{_SA_OUT}/logs/stiffness.log",
    benchmark:
        f"{_SA_OUT}/logs/stiffness.tsv"
    conda:
        "envs/pipeline.yaml"
    threads: 1
    params:
        work=_sa_os.path.normpath(_sa_os.path.join(SA["work"], "..", "stiffness")),
    run:
        _sa_run(
            [
                input.driver,
                "--simulate",
                "--work",
                params.work,
                "--csv",
                output.csv,
                "--chart",
                output.png,
            ],
            log[0],
        )
