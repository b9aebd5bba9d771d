"""The Snakemake workflow: lint, the paper-scale DAG, config validation, and a real `tiny` run.

The end-to-end test runs the `tiny` preset (both engines, every case, IFC at 5 deg) in a temporary
working directory with the repository's Snakefile, then checks every figure and the report, that a
second run has nothing to do, that one changed parameter reruns only what it affects, and that a
run killed in the middle of a simulation resumes with --rerun-incomplete to the same results.
"""

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd
import pytest
import yaml

from rules.scripts import configcheck, workflow_lib

ROOT = Path(__file__).resolve().parents[1]

SNAKEMAKE = [sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile")]
CASES = ("hopper30", "hopper45", "hopper60", "shaken", "shear")
ENGINES = ("liggghts", "lammps")
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"

pytestmark = pytest.mark.workflow


@pytest.fixture
def tmp_path():
    """A private scratch folder (not pytest's rotating basetemp, which a concurrent pytest session on
    the same machine may prune while a long workflow test still runs in it)."""
    d = Path(tempfile.mkdtemp(prefix="test_workflow-"))
    yield d
    shutil.rmtree(d, ignore_errors=True)


def snakemake(args, workdir, timeout=300, check=False):
    """Run snakemake in its own process group (killed whole on timeout); return (rc, output)."""
    proc = subprocess.Popen(
        SNAKEMAKE + ["-d", str(workdir)] + list(args),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
    )
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, _ = proc.communicate()
        pytest.fail(f"snakemake {' '.join(args)} timed out after {timeout} s:\n{out[-4000:]}")
    if check and proc.returncode != 0:
        pytest.fail(f"snakemake {' '.join(args)} failed (rc {proc.returncode}):\n{out[-6000:]}")
    return proc.returncode, out


def job_counts(output: str) -> dict:
    """{rule: count} from snakemake's 'Job stats' table."""
    block = output.split("Job stats:", 1)[1] if "Job stats:" in output else ""
    counts = {}
    for line in block.splitlines()[3:]:
        parts = line.split()
        if len(parts) != 2 or not parts[1].isdigit():
            if counts:
                break
            continue
        counts[parts[0]] = int(parts[1])
    return counts


def write_override(path: Path, preset: str, override: dict) -> Path:
    path.write_text(yaml.safe_dump({"presets": {preset: override}}))
    return path


# ------------------------------------------------------------------ static checks (seconds)
def test_lint_is_clean(tmp_path):
    """`snakemake --lint` reports nothing (exit 0 and the 'good condition' message)."""
    rc, out = snakemake(["--lint"], tmp_path, timeout=120)
    assert rc == 0 and "good condition" in out, out[-3000:]


def test_dry_run_of_the_paper_workflow_has_the_whole_matrix(tmp_path):
    """5 cases x 2 engines x 1 seed: 10 simulations, analyses, contact checks and scene pictures, 8 hopper
    profiles (3 hoppers + the shaken one, 2 engines); the fidelity levers add 8 runs (hopper60_mu02 on
    both engines, hopper60_mu10, hopper60_full and the four shear levers on LAMMPS); the 8 fidelity
    conventions over the 10 runs, less the 4 non-hopper runs for 'pile', are 76 analyses, the 3 lever
    conventions over the 8 lever runs 24: 100; one IFC, compare, fidelity and report."""
    rc, out = snakemake(["-n", "--config", "preset=paper"], tmp_path, timeout=120)
    assert rc == 0, out[-3000:]
    counts = job_counts(out)
    expected = {
        "all": 1,
        "analyse": 10,
        "analyse_convention": 100,
        "compare": 1,
        "fidelity": 1,
        "ifc": 1,
        "report": 1,
        "simulate": 18,
        "contact_check": 10,
        "scene_picture": 10,
        "flow_profile": 8,
    }
    assert counts == {**expected, "total": sum(expected.values())}, counts
    assert not (tmp_path / "results").exists(), "a dry run must not create outputs"


def simulate_commands(C):
    """{(engine, case): the argument list rule simulate runs}, built as its run: block builds it."""
    from types import SimpleNamespace as NS

    out = {}
    for engine, case, seed in workflow_lib.runs(C):
        wc = NS(engine=engine, case=case, seed=seed)
        params = NS(
            engine=engine,
            scene=workflow_lib.scene_of(C, case),
            launcher=workflow_lib.launcher(C, engine),
            deck_vars=workflow_lib.var_args(C, engine, case, seed),
        )
        cmd = workflow_lib.simulate_command(
            NS(launcher=str(ROOT / "inputs" / "run.py")),
            NS(sim=f"results/sim/{engine}/{case}/seed{seed}"),
            params,
            C["resources"][engine]["tasks"],
        )
        out[(engine, case)] = " ".join(map(str, cmd))
        assert wc.engine == cmd[cmd.index("--engine") + 1]
    return out


def test_deck_parameters_reach_the_launcher_as_vars():
    """config -> params -> `--var NAME VALUE` (run.py's -var), renamed per engine, with MPI resources."""
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    cmds = simulate_commands(configcheck.resolve(config, "paper"))
    lammps, liggghts = cmds[("lammps", "hopper30")], cmds[("liggghts", "hopper30")]
    assert "--engine lammps --scene hopper --out results/sim/lammps/hopper30/" in lammps
    for text in (
        "--var psi 30.0",
        "--var kn_hat 1000000.0",
        "--var gn_hat 317.0",
        "--var mu 0.5",
        "--var dt_frac 0.01",
        "--var n_particles 5000",
        "--var steps_transient 400000",
        "--var allow_large_timestep false",
        "--np 1",
    ):
        assert text in lammps, (text, lammps)
    for text in (
        "--var psi 30.0",
        "--var n_particles 5000",
        "--var steps_transient 400000",
        "--var allow_large_timestep false",
        "--var dt_max_frac 0.05",
        "--np 1",
    ):
        assert text in liggghts, (text, liggghts)
    # `mpi: auto` leaves the launcher to run.py (its engine's own; none for one rank)
    assert "--launcher" not in lammps and "--launcher" not in liggghts, (lammps, liggghts)


def test_every_schema_key_has_type_description_unit_default_and_bounds():
    """The schema promise: each leaf key has a type, a description with a unit in [...], a default,
    and bounds (min/max for numbers, enum or pattern for strings)."""
    schema = configcheck.load_schema()
    leaves = []

    def walk(node, path, required=()):
        node = configcheck._deref(node, schema)
        if node.get("type") == "object" and "properties" in node:
            for key, sub in node["properties"].items():
                walk(sub, path + [key], node.get("required", ()))
        elif path:
            leaves.append((".".join(path), node, path[-1] in required))
            # into the schema of map entries (a case), not into verbatim engine-only deck values
            if (
                node.get("type") == "object"
                and isinstance(node.get("additionalProperties"), dict)
                and "engine_vars" not in path
            ):
                walk(node["additionalProperties"], path + ["<name>"])

    walk(schema, [])
    for name in ("hopper", "shaken", "shear"):
        walk(schema["$defs"][name], ["scenes", name])
    walk(schema["$defs"]["speed_accuracy"], ["speed_accuracy"])
    assert len(leaves) > 30
    for key, node, required in leaves:
        assert "type" in node and node.get("description"), key
        assert "default" in node or required, f"{key}: no default"
        t = node["type"]
        if t == "object":
            continue  # a mapping (case table, overrides, engine-only deck variables): no unit, no bounds
        assert re.search(r"\[[^\]]+\]", node["description"]), f"{key}: no [unit] in description"
        if t in ("number", "integer", ["number", "null"]) and "enum" not in node:
            assert ("minimum" in node or "exclusiveMinimum" in node) and (
                "maximum" in node or "exclusiveMaximum" in node or "enum" in node
            ), key
        elif t == "string":
            assert "enum" in node or "pattern" in node or "minLength" in node, key
        elif t == "array":
            assert "items" in node and "minItems" in node, key


def test_presets_are_valid_and_schema_defaults_are_the_papers():
    """All three presets validate; an empty paper preset resolves to the paper's values."""
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    for preset in ("paper", "quick", "tiny"):
        configcheck.resolve(config, preset)
    bare = configcheck.resolve({"presets": {"paper": {}}})
    assert bare["physics"] == {
        "kn_hat": 1.0e6,
        "gn_hat": 317.0,
        "mu": 0.5,
        "dt_frac": 0.01,
        "allow_large_timestep": False,
    }
    assert bare["scenes"]["shear"]["phi"] == 0.82 and bare["scenes"]["shear"]["gdot_hat"] == 8.23e-6
    assert bare["scenes"]["shaken"]["amplitude"] == 8.0 and bare["scenes"]["shaken"]["period_tc"] == 640.0
    assert [bare["cases"][c].get("vars", {}).get("psi") for c in ("hopper30", "hopper45", "hopper60")] == [30, 45, 60]


def test_schema_timestep_bounds_are_the_physics_in_limits():
    """The schema's bounds of physics.dt_frac restate inputs/common/physics.in's dt_max_frac and
    dt_max_frac_hard (their one definition), which the workflow passes to the decks' guard."""
    from inputs.physics import timestep_limits

    physics = configcheck.load_schema()["properties"]["physics"]
    limits = timestep_limits()
    assert (limits.guard, limits.hard) == (0.05, 0.64)
    assert physics["then"]["properties"]["dt_frac"]["maximum"] == limits.guard == workflow_lib.DT_FRAC_LIMIT
    assert physics["properties"]["dt_frac"]["maximum"] == limits.hard == workflow_lib.DT_FRAC_HARD_LIMIT
    for engine in ("lammps", "liggghts"):
        declared = workflow_lib.deck_declarations(ROOT / "inputs" / engine / "in.shear", ROOT / "inputs")
        assert declared["dt_max_frac"].path.endswith("common/physics.in"), declared["dt_max_frac"]


def test_schema_steady_state_defaults_are_the_steady_in_ones():
    """The schema's defaults of the steady-state test restate inputs/common/steady.in (the decks' one
    definition; both engines include it): every steady_* key of each scene, its value and its declaring file."""
    from inputs.physics import index_defaults

    steady_in = index_defaults(str(ROOT / "inputs" / "common" / "steady.in"))
    schema = configcheck.load_schema()
    seen = set()
    for scene in ("hopper", "shaken", "shear"):
        for key, node in schema["$defs"][scene]["properties"].items():
            if not key.startswith("steady_"):
                continue
            node = {**configcheck._deref(node, schema), **{k: v for k, v in node.items() if k != "$ref"}}
            assert node["default"] == steady_in[key], (scene, key, node["default"], steady_in[key])
            seen.add(key)
            for engine in ("lammps", "liggghts"):
                declared = workflow_lib.deck_declarations(ROOT / "inputs" / engine / f"in.{scene}", ROOT / "inputs")
                assert declared[key].path.endswith("common/steady.in"), (engine, scene, declared[key])
    assert seen == set(steady_in), set(steady_in) ^ seen


def test_speed_accuracy_section_has_schema_defaults_and_named_errors():
    """The top-level speed_accuracy section is filled from the schema's $defs/speed_accuracy (the one
    set of defaults of rule speed_accuracy and of benchmarks/speed_accuracy.py) and a bad value is
    refused naming its key and range."""
    sa = configcheck.speed_accuracy_config({})
    assert sa["ref_n"] == 400 and sa["n_boot"] == 200 and sa["quick"]["n"] == 5000
    assert "quick" not in sa["levers"] and sa["fixture_reference"] == "paper"
    assert configcheck.speed_accuracy_config({"speed_accuracy": {"quick": {"n": 400}}})["quick"]["dt"] == 0.02
    with pytest.raises(configcheck.ConfigError, match=r"speed_accuracy\.quick\.dt = 5: .*<= 1\.0"):
        configcheck.speed_accuracy_config({"speed_accuracy": {"quick": {"dt": 5}}})
    with pytest.raises(configcheck.ConfigError, match=r"speed_accuracy\.levers\.0 = 'speed'"):
        configcheck.speed_accuracy_config({"speed_accuracy": {"levers": ["speed"]}})


def test_every_deck_variable_the_workflow_passes_is_declared_by_its_deck():
    """No config key silently misses its deck variable (the deck would run with its own default)."""
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    for preset in ("paper", "quick", "tiny"):
        C = configcheck.resolve(config, preset)
        assert workflow_lib.check_deck_variables(C, ROOT / "inputs") == []
    bogus = configcheck.deep_merge(
        config, {"presets": {"tiny": {"scenes": {"shear": {"engine_vars": {"lammps": {"no_such_variable": 1}}}}}}}
    )
    problems = workflow_lib.check_deck_variables(configcheck.resolve(bogus, "tiny", inputs_dir=None), ROOT / "inputs")
    assert problems and "scenes.shear.engine_vars.lammps.no_such_variable" in problems[0]
    with pytest.raises(
        configcheck.ConfigError, match=r"presets\.tiny\.scenes\.shear\.engine_vars\.lammps\.no_such_variable"
    ):
        configcheck.resolve(bogus, "tiny")


# invalid config: (override of the tiny preset, key named in the error, allowed range named)
INVALID = [
    ({"physics": {"dt_frac": 0.2}}, "presets.tiny.physics.dt_frac", "<= 0.05"),
    ({"scenes": {"shear": {"phi": 0.9}}}, "presets.tiny.scenes.shear.phi", "< 0.84"),
    ({"cases": {"hopper30": {"vars": {"psi": 90.0}}}}, "presets.tiny.cases.hopper30.vars.psi", "< 90"),
    ({"engines": ["lammps", "gromacs"]}, "presets.tiny.engines.1", "one of liggghts, lammps"),
    ({"scenes": {"hopper": {"n_particle": 300}}}, "presets.tiny.scenes.hopper.n_particle", "allowed keys"),
    ({"ifc": {"step": 0.0}}, "presets.tiny.ifc.step", ">= 0.1"),
]


@pytest.mark.parametrize("override,key,allowed", INVALID, ids=[k for _, k, _ in INVALID])
def test_invalid_config_fails_before_any_job_naming_the_key(tmp_path, override, key, allowed):
    """A real (not dry) run with a bad value stops at start-up, names the key and the range, runs nothing."""
    extra = write_override(tmp_path / "bad.yaml", "tiny", override)
    rc, out = snakemake(
        ["--cores", "1", "--config", "preset=tiny", "--configfile", str(ROOT / "config.yaml"), str(extra)],
        tmp_path / "wd",
        timeout=120,
    )
    assert rc != 0
    assert key in out and allowed in out, out[-3000:]
    assert not (tmp_path / "wd" / "results").exists(), "no job may run on an invalid config"


def test_large_timestep_needs_the_explicit_override():
    """dt/t_c = 0.2 is accepted with physics.allow_large_timestep and reaches both decks' guards."""
    config = configcheck.deep_merge(
        yaml.safe_load((ROOT / "config.yaml").read_text()),
        {"presets": {"tiny": {"physics": {"dt_frac": 0.2, "allow_large_timestep": True}}}},
    )
    cmds = simulate_commands(configcheck.resolve(config, "tiny"))
    assert len(cmds) == 10
    for cmd in cmds.values():
        assert "--var dt_frac 0.2" in cmd, cmd
        assert "--var allow_large_timestep true" in cmd and "--var dt_max_frac 0.64" in cmd, cmd


# ------------------------------------------------------------------ the real tiny run
@pytest.fixture(scope="module")
def tiny_run():
    workdir = Path(tempfile.mkdtemp(prefix="test_workflow_tiny-"))
    t0 = time.time()
    # a hang guard, not a speed check: the run took 295 s on 2 otherwise idle cores, and more than 600 s with
    # a paper-scale simulation on one of them
    rc, out = snakemake(["--cores", "2", "--config", "preset=tiny"], workdir, timeout=1800)
    seconds = time.time() - t0
    (workdir / "snakemake.out").write_text(out)
    print(f"tiny workflow: rc {rc} in {seconds:.1f} s ({workdir})")
    yield workdir, rc, out
    if not os.environ.get("TEST_WORKFLOW_KEEP"):  # set it to inspect the tiny run's results
        shutil.rmtree(workdir, ignore_errors=True)


@pytest.mark.engine  # the tiny preset's simulations (snakemake starts both engines)
def test_tiny_end_to_end_produces_every_figure_and_the_report(tiny_run):
    workdir, rc, out = tiny_run
    assert rc == 0, out[-8000:]
    res = workdir / "results" / "tiny"
    figures = [res / "ifc" / "fig2.png", res / "ifc" / "fig3.png", res / "compare" / "fig4.png"]
    for fig in figures:
        assert fig.read_bytes()[:8] == PNG_MAGIC and fig.stat().st_size > 5000, fig
    for engine in ENGINES:
        for case in CASES:
            sim = res / "sim" / engine / case / "seed1"
            meta = json.loads((sim / "meta.json").read_text())
            assert meta["ok"] and meta["engine"] == engine, meta
            assert sorted(sim.glob("pairs.*.dump")) and sorted(sim.glob("atoms.*.dump"))
            ana = res / "analysis" / engine / case / "seed1"
            for name in ("particles.parquet", "contacts.parquet", "cdfs.csv", "summary.json"):
                assert (ana / name).is_file(), ana / name
            window = json.loads((ana / "summary.json").read_text())["conventions"]["y_window"]
            # hoppers: funnel only; LIGGGHTS shear: without its rough-wall grains; LAMMPS shear: everything
            assert (window is None) == (case == "shear" and engine == "lammps"), (engine, case, window)
            assert (res / "logs" / "simulate" / engine / case / "seed1.log").stat().st_size > 0
            assert (res / "benchmarks" / "simulate" / engine / case / "seed1.tsv").is_file()
            check = json.loads((ana / "contact_check.json").read_text())
            assert check["ok"] and check["pairs_dumped"] == check["pairs_found"], (engine, case, check["problem"])
            pictures = res / "pictures" / engine / case / "seed1"
            assert (pictures / "scene.png").read_bytes()[:8] == PNG_MAGIC, pictures
            if case != "shear":
                assert (pictures / "profile.png").read_bytes()[:8] == PNG_MAGIC, pictures
                assert json.loads((pictures / "flow.json").read_text())["frames"] >= 2
    report = (res / "report.md").read_text()
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", report)
    n_pictures = len(CASES) * len(ENGINES) + (len(CASES) - 1) * len(ENGINES)
    assert len(links) == 3 + n_pictures and all((res / link).is_file() for link in links), links
    assert "## The simulations, per case" in report
    assert "## The paper's statements against this reproduction" in report
    from postproc.fidelity import STATEMENTS

    verdicts = pd.read_csv(res / "fidelity" / "statements.csv")
    assert list(verdicts["key"]) == [st.key for st in STATEMENTS]
    assert verdicts["verdict"].str.match(r"^(reproduced|not reproduced|not testable)").all()
    for st in STATEMENTS:
        assert f"`{st.key}`" in report, st.key
    for engine in ENGINES:
        for case in CASES:
            assert re.search(rf"^\| {case} \| {engine} \|", report, re.MULTILINE), (case, engine)
    # the tiny transients are shorter than four blocks of the steady-state test: each ends at its cap, the
    # config's steps_transient
    tiny = configcheck.resolve(yaml.safe_load((ROOT / "config.yaml").read_text()), "tiny")
    steady_part = report.split("## Steady state", 1)[1]
    for engine in ENGINES:
        for case in CASES:
            c = tiny["cases"][case]
            cap = (c.get("vars") or {}).get("steps_transient", tiny["scenes"][c["scene"]]["steps_transient"])
            # (the LIGGGHTS shear writes its contact number only while the test runs: none here)
            level = (
                r"no contact-number series .*\| — "
                if (engine, c["scene"]) == ("liggghts", "shear")
                else r"never \| 100 % "
            )
            row = rf"^\| {case} \| {engine} \| 1 \| \d+ \| cap at {cap} \| {level}\|$"
            assert re.search(row, steady_part, re.MULTILINE), (case, engine, cap)
    table = pd.read_csv(res / "compare" / "table.csv")
    assert len(table) == len(CASES) * len(ENGINES)
    assert not list(res.rglob("*.tmp")) and not list(res.rglob(".scratch")), "scratch files left behind"


@pytest.mark.engine  # the tiny preset's simulations (snakemake starts both engines)
def test_snakemake_report_html_holds_every_figure(tiny_run):
    """Reason: `snakemake --report` (make report) on the finished tiny run writes one self-contained HTML file
    that embeds every registered figure: Figs. 2-4 and each run's scene and hopper profile."""
    workdir, rc, _ = tiny_run
    assert rc == 0
    html = workdir / "results" / "tiny" / "report.html"
    rc, out = snakemake(["--config", "preset=tiny", "--report", str(html)], workdir, timeout=300)
    assert rc == 0 and html.is_file(), out[-3000:]
    text = html.read_text(errors="replace")
    res = workdir / "results" / "tiny"
    figures = [res / "ifc" / "fig2.png", res / "ifc" / "fig3.png", res / "compare" / "fig4.png"]
    figures += sorted(res.glob("pictures/*/*/seed1/*.png"))
    assert len(figures) == 3 + len(CASES) * len(ENGINES) + (len(CASES) - 1) * len(ENGINES)
    import base64

    for fig in figures:
        encoded = base64.b64encode(fig.read_bytes()).decode()
        assert encoded[:2000] in text, f"{fig} is not embedded in {html}"
    assert "Scenes (Fig. 4(a))" in text and "Hopper profiles" in text


def test_hopper_analysis_window_is_the_funnel_of_each_deck():
    """postproc.scene.analysis_window from DECK_META facts (as in meta.json of real runs): LAMMPS hoppers from
    the lowest outlet position to the calm zone's bottom, LIGGGHTS hoppers from the lowest outlet to 1 d_p
    above the highest wall top (its head zone), LIGGGHTS shear |y| <= wall_inner_y, LAMMPS shear none."""
    from postproc.scene import analysis_window

    lammps = {
        "scene_geometry": {"outlet_y": 0.0, "calm_zone": [87.94, 90.94]},
        "shaking": {"amplitude": 8, "angle_deg": 90.0},
    }
    assert analysis_window(lammps) == pytest.approx((-8.0, 87.94))
    lammps["shaking"] = {"amplitude": 0, "angle_deg": 90.0}
    assert analysis_window(lammps) == pytest.approx((0.0, 87.94))
    liggghts = {"outlet_y": 16, "wall_top_y": 41.98, "amplitude": 2, "shake_angle": 90.0}
    assert analysis_window(liggghts) == pytest.approx((14.0, 44.98))
    assert analysis_window({"gdot": 0.006, "box_side": 69.3}) is None  # LAMMPS shear
    assert analysis_window({"wall_inner_y": 6.48, "wall_speed": 3.86}) == pytest.approx((-6.48, 6.48))


@pytest.mark.engine  # the tiny preset's simulations (snakemake starts both engines)
def test_second_run_has_nothing_to_do(tiny_run):
    workdir, rc, _ = tiny_run
    assert rc == 0
    rc, out = snakemake(["-n", "--config", "preset=tiny"], workdir, timeout=120)
    assert rc == 0 and "Nothing to be done" in out, out[-3000:]


@pytest.mark.engine  # the tiny preset's simulations (snakemake starts both engines)
def test_one_changed_parameter_reruns_only_what_it_affects(tiny_run, tmp_path):
    """psi of hopper30 changes: its 2 simulations + 2 analyses, then compare and report; not the IFC."""
    workdir, rc, _ = tiny_run
    assert rc == 0
    extra = write_override(tmp_path / "psi.yaml", "tiny", {"cases": {"hopper30": {"vars": {"psi": 31.0}}}})
    rc, out = snakemake(
        ["-n", "--config", "preset=tiny", "--configfile", str(ROOT / "config.yaml"), str(extra)], workdir, timeout=120
    )
    assert rc == 0, out[-3000:]
    counts = job_counts(out)
    expected = {
        "all": 1,
        "analyse": 2,
        "compare": 1,
        "report": 1,
        "simulate": 2,
        "contact_check": 2,
        "scene_picture": 2,
        "flow_profile": 2,
    }
    assert {k: counts.get(k) for k in expected} == expected and "ifc" not in counts, counts
    rerun = set(re.findall(r"output: results/tiny/sim/(\w+)/(\w+)/seed1", out))
    assert rerun == {("liggghts", "hopper30"), ("lammps", "hopper30")}, rerun


@pytest.mark.engine  # the tiny preset's simulations (snakemake starts both engines)
def test_killed_run_resumes_with_rerun_incomplete_to_the_same_results(tiny_run):
    """Take one run (lammps/shear) back to "not done yet", start the workflow for its analysis and SIGKILL
    the whole process group while the simulation runs: nothing that looks complete is left; after the documented
    `--unlock`, `--rerun-incomplete` finishes and reproduces the uninterrupted run's contacts exactly."""
    workdir, rc, _ = tiny_run
    assert rc == 0
    res = workdir / "results" / "tiny"
    sim = res / "sim" / "lammps" / "shear" / "seed1"
    analysis = res / "analysis" / "lammps" / "shear" / "seed1"
    reference = pd.read_parquet(analysis / "contacts.parquet")
    shutil.rmtree(sim)
    shutil.rmtree(analysis)
    log = res / "logs" / "simulate" / "lammps" / "shear" / "seed1.log"
    log.unlink()
    target = str((analysis / "contacts.parquet").relative_to(workdir))
    proc = subprocess.Popen(
        SNAKEMAKE + ["-d", str(workdir), "--cores", "1", "--config", "preset=tiny", "--", target],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    deadline = time.time() + 120
    while time.time() < deadline and not (log.exists() and "Step" in log.read_text(errors="replace")):
        time.sleep(0.2)
    assert log.exists(), "the simulation never started"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not sim.exists(), "a killed simulation left an output directory that looks complete"
    assert not (analysis / "contacts.parquet").exists()
    # a SIGKILL leaves snakemake's lock behind: release it (the documented step), then resume
    snakemake(["--unlock", "--config", "preset=tiny"], workdir, timeout=120, check=True)
    rc, out = snakemake(
        ["--cores", "1", "--config", "preset=tiny", "--rerun-incomplete", "--", target], workdir, timeout=300
    )
    assert rc == 0, out[-4000:]
    assert json.loads((sim / "meta.json").read_text())["ok"]
    assert not list(sim.parent.glob("seed1.tmp-*")), "the killed run's scratch folder was not cleaned up"
    pd.testing.assert_frame_equal(pd.read_parquet(analysis / "contacts.parquet"), reference)
