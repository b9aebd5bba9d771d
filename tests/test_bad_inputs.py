"""Hostile and broken input, class by class: every case builds the bad input, runs the real entry point
(`inputs/run.py`, `python -m postproc`, `python -m ifc`, `rules/scripts/configcheck.py`, the workflow),
and asserts the exit status, that the message names the key, file or line, that no traceback reaches the
user, and that a previous good output is byte-identical afterwards.

Classes: 1 values reaching a shell or an engine as code; 2 publishing that could lose or mix results;
3 physically impossible dumps; 4 values that pass but are wrong; 5 tracebacks instead of messages;
6 resources (MPI ranks and --cores).
"""
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace as NS

import numpy as np
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "rules" / "scripts"))
sys.path.insert(0, str(ROOT / "inputs"))
import configcheck  # noqa: E402
import deckvars  # noqa: E402
import run as launcher  # noqa: E402
import workflow_lib  # noqa: E402

from postproc import atomic  # noqa: E402

FIX = ROOT / "tests" / "fixtures" / "postproc" / "lammps_chain"
CONFIG = yaml.safe_load((ROOT / "config.yaml").read_text())
DECKS = sorted(ROOT.glob("inputs/*/in.*"))
SNAKEMAKE = [sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile")]


# ------------------------------------------------------------------------------------ helpers
def tree(folder) -> dict:
    """{relative path: bytes} of every file below ``folder`` (byte-identity of a previous output)."""
    folder = Path(folder)
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def call(main, args, capsys) -> tuple[int, str]:
    """Run a CLI's main(argv) in-process; (exit status, stderr).  argparse errors exit through SystemExit."""
    try:
        rc = main([str(a) for a in args])
    except SystemExit as exc:
        rc = exc.code
    cap = capsys.readouterr()
    assert "Traceback" not in cap.err + cap.out
    return rc, cap.err


def postproc(capsys, *args):
    from postproc.__main__ import main
    return call(main, args, capsys)


def ifc(capsys, *args):
    from ifc.__main__ import main
    return call(main, args, capsys)


def run_py(capsys, *args):
    return call(launcher.main, args, capsys)


def edit_line(path: Path, line: int, text: str | None) -> Path:
    """Replace (or, with None, delete) 1-based ``line`` of a text file; returns the path."""
    lines = path.read_text().splitlines(keepends=True)
    if text is None:
        del lines[line - 1]
    else:
        lines[line - 1] = text + "\n"
    path.write_text("".join(lines))
    return path


def fixture_copy(tmp_path) -> Path:
    """The LAMMPS-layout chain fixture (pairs.dump, atoms.dump, meta.json) in a fresh folder."""
    d = tmp_path / "dumps"
    shutil.copytree(FIX, d)
    return d


def bad_config(tmp_path, override: dict, preset: str = "tiny") -> Path:
    """config.yaml with ``override`` deep-merged into one preset, written to a file."""
    path = tmp_path / "config.yaml"
    path.write_text(yaml.safe_dump(configcheck.deep_merge(CONFIG, {"presets": {preset: override}})))
    return path


def configcheck_main(capsys, *args):
    return call(configcheck.main, args, capsys)


@pytest.fixture(scope="module")
def good_analysis(tmp_path_factory):
    """One good `postproc analyse` output of the chain fixture (copied per test as the previous result)."""
    from postproc.__main__ import main
    d = tmp_path_factory.mktemp("good") / "analysis"
    assert main(["analyse", "--pairs", str(FIX / "pairs.dump"), "--atoms", str(FIX / "atoms.dump"),
                 "--out", str(d), "--n-boot", "20"]) == 0
    return d


@pytest.fixture
def previous(tmp_path, good_analysis):
    """(out folder holding a previous good analysis, its bytes)."""
    out = tmp_path / "out"
    shutil.copytree(good_analysis, out)
    return out, tree(out)


@pytest.fixture
def previous_run(tmp_path):
    """A previous good simulation folder (what run.py published before) and its bytes."""
    out = tmp_path / "sim"
    out.mkdir()
    (out / "meta.json").write_text('{"ok": true}')
    (out / "pairs.100.dump").write_text("ITEM: TIMESTEP\n100\n")
    return out, tree(out)


@pytest.fixture
def open_tmp():
    """A scratch folder another user can enter (pytest's own are private to root)."""
    d = Path(tempfile.mkdtemp(prefix="bad_inputs-"))
    d.chmod(0o755)
    yield d
    for p in [d, *d.rglob("*")]:
        if p.is_dir() and not p.is_symlink():
            p.chmod(0o755)
    shutil.rmtree(d, ignore_errors=True)


def unprivileged(cmd, **kw) -> subprocess.CompletedProcess:
    """Run ``cmd`` as a user without rights on root's files (as root: as `nobody`), so that
    permissions are enforced as they are for a normal user."""
    extra = {}
    if os.geteuid() == 0:
        extra = {"user": "nobody", "group": "nogroup", "extra_groups": []}
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1", "PYTHONPATH": f"{ROOT}{os.pathsep}{ROOT / 'inputs'}",
           "MPLCONFIGDIR": tempfile.mkdtemp(prefix="mpl-"), "HOME": "/tmp"}
    Path(env["MPLCONFIGDIR"]).chmod(0o777)
    return subprocess.run([str(c) for c in cmd], cwd=ROOT, env=env, capture_output=True, text=True, timeout=180,
                          **extra, **kw)


def snakemake(args, workdir, timeout=240):
    proc = subprocess.run(SNAKEMAKE + ["-d", str(workdir)] + [str(a) for a in args], capture_output=True,
                          text=True, timeout=timeout)
    return proc.returncode, proc.stdout + proc.stderr


def probe_deck(tmp_path, body="print DECK_DONE\n", name="in.probe") -> Path:
    """A one-line LAMMPS/LIGGGHTS deck that declares one number and includes the physics."""
    deck = tmp_path / name
    deck.write_text("variable shift index 5.0  # a length [d_p]\ninclude ${inputs_dir}/common/physics.in\n" + body)
    return deck


# ===================================================== class 1: values that reach a shell or an engine
def test_mpi_launcher_with_command_substitution_is_refused_by_the_config_check(tmp_path, capsys):
    """Reason: resources.<engine>.mpi was pasted into a bash command; `$(...)` in it ran a command."""
    marker = tmp_path / "PWNED"
    cfg = bad_config(tmp_path, {"resources": {"lammps": {"mpi": f"mpiexec '$(touch {marker})'"}}})
    rc, err = configcheck_main(capsys, "--config", cfg, "--preset", "tiny")
    assert rc == 1 and "presets.tiny.resources.lammps.mpi" in err and "matching" in err
    assert not marker.exists()


@pytest.mark.workflow
def test_mpi_launcher_with_command_substitution_stops_the_workflow_before_any_job(tmp_path):
    """Reason: the same value through a real snakemake start: refused by key, no job, no command run."""
    marker = tmp_path / "PWNED"
    extra = tmp_path / "extra.yaml"
    extra.write_text(yaml.safe_dump({"presets": {"tiny": {"resources": {"lammps": {"mpi": f"x; touch {marker}"}}}}}))
    rc, out = snakemake(["--cores", "1", "--config", "preset=tiny", "--configfile", ROOT / "config.yaml", extra],
                        tmp_path / "wd")
    assert rc != 0 and "presets.tiny.resources.lammps.mpi" in out, out[-3000:]
    assert not marker.exists() and not (tmp_path / "wd" / "results").exists()


def test_simulate_command_is_an_argument_list_with_the_launcher_as_one_word():
    """Reason: the rule's command is built as a list; the launcher is one argument that run.py splits."""
    C = configcheck.resolve(configcheck.deep_merge(CONFIG, {"presets": {"tiny": {
        "resources": {"lammps": {"mpi": "srun --mpi=pmi2"}}}}}), "tiny")
    params = NS(engine="lammps", scene="shear", launcher=workflow_lib.launcher(C, "lammps"),
                deck_vars=workflow_lib.var_args(C, "lammps", "shear", 1, ROOT / "inputs"))
    cmd = workflow_lib.simulate_command(NS(launcher="run.py"), NS(sim="out"), params, 1)
    assert isinstance(cmd, list) and cmd[cmd.index("--launcher") + 1] == "srun --mpi=pmi2"
    assert all(isinstance(a, str) for a in cmd)


def test_run_logged_never_hands_its_arguments_to_a_shell(tmp_path):
    """Reason: the workflow's helper runs an argument list; shell syntax in a value stays literal text."""
    marker = tmp_path / "PWNED"
    log = tmp_path / "log"
    workflow_lib.run_logged(["echo", f"$(touch {marker}); touch {marker}"], log, echo=True)
    assert not marker.exists()
    assert log.read_text().strip() == f"$(touch {marker}); touch {marker}"


@pytest.mark.parametrize("value,bad", [
    ("mpiexec $(touch {m})", "$(touch"),
    ("mpiexec; touch {m}", "mpiexec;"),
    ("mpiexec `touch {m}`", "`touch"),
    ("mpiexec | touch {m}", "|"),
])
def test_launcher_with_shell_syntax_is_refused_by_run_py(tmp_path, capsys, previous_run, value, bad):
    """Reason: run.py splits --launcher into words; a word a shell would act on is refused, nothing runs."""
    out, before = previous_run
    marker = tmp_path / "PWNED"
    rc, err = run_py(capsys, "--engine", "lammps", "--scene", "shear", "--out", out, "--launcher",
                     value.format(m=marker))
    assert rc == 1 and "--launcher" in err and bad in err
    assert not marker.exists() and tree(out) == before and not list(tmp_path.glob("sim.tmp-*"))


def test_launcher_that_cannot_be_split_is_refused(capsys, previous_run):
    """Reason: an unbalanced quote made shlex raise; the message names the option."""
    out, before = previous_run
    rc, err = run_py(capsys, "--engine", "lammps", "--scene", "shear", "--out", out, "--launcher", 'mpiexec "-n')
    assert rc == 1 and "--launcher" in err and "cannot be split" in err
    assert tree(out) == before


def test_python_variable_with_a_command_is_refused_by_run_py(tmp_path, capsys, previous_run):
    """Reason: the LIGGGHTS decks ran `shell ${python} ...`; no deck names an interpreter now, so the
    variable is undeclared and refused before LIGGGHTS starts."""
    out, before = previous_run
    marker = tmp_path / "PWNED"
    rc, err = run_py(capsys, "--engine", "liggghts", "--scene", "hopper", "--out", out,
                     "--var", "python", f"python3; touch {marker}")
    assert rc == 1 and "--var python" in err and "declares no such variable" in err
    assert not marker.exists() and tree(out) == before


def test_python_engine_var_with_a_command_is_refused_by_the_config_check(tmp_path, capsys):
    """Reason: engine_vars.liggghts.python passed every check and reached the deck's shell line."""
    marker = tmp_path / "PWNED"
    cfg = bad_config(tmp_path, {"scenes": {"hopper": {"engine_vars": {"liggghts": {"python": f"python3; touch {marker}"}}}}})
    rc, err = configcheck_main(capsys, "--config", cfg, "--preset", "tiny")
    assert rc == 1 and "presets.tiny.scenes.hopper.engine_vars.liggghts.python" in err
    assert not marker.exists()


def test_value_with_blanks_cannot_become_geometry_arguments(tmp_path, capsys, previous_run):
    """Reason: a phi of "0.82 --out DIR" became extra arguments of make_geometry.py inside the deck."""
    out, before = previous_run
    elsewhere = tmp_path / "elsewhere"
    rc, err = run_py(capsys, "--engine", "liggghts", "--scene", "shear", "--out", out,
                     "--var", "phi", f"0.82 --out {elsewhere}")
    assert rc == 1 and "phi" in err and "number" in err and "in.shear" in err
    assert not elsewhere.exists() and tree(out) == before


def test_engine_var_with_blanks_is_refused_by_the_config_check_naming_the_key(tmp_path, capsys):
    """Reason: engine_vars are free-form in the schema; the deck kind check names the config key."""
    cfg = bad_config(tmp_path, {"scenes": {"hopper": {"engine_vars": {"liggghts": {"seed_phi": "0.45 --out /tmp/x"}}}}})
    rc, err = configcheck_main(capsys, "--config", cfg, "--preset", "tiny")
    assert rc == 1 and "presets.tiny.scenes.hopper.engine_vars.liggghts.seed_phi" in err and "number" in err


@pytest.mark.parametrize("name,value,kind", [
    ("n_particles", "5000.5", "integer"),
    ("psi", "${kn}", "number"),
    ("psi", "$(v_kn)", "number"),
    ("seed_style", "random print", "word"),
    ("allow_large_timestep", "maybe", "boolean"),
    ("psi", "nan", "number"),
    ("psi", "inf", "number"),
])
def test_var_value_of_the_wrong_kind_is_refused_before_the_run(capsys, previous_run, name, value, kind):
    """Reason: every -var value is checked against its variable's declared kind before the engine starts."""
    out, before = previous_run
    rc, err = run_py(capsys, "--engine", "lammps", "--scene", "hopper", "--out", out, "--var", name, value)
    assert rc == 1 and f"--var {name}" in err and kind in err and "in.hopper" in err
    assert tree(out) == before


def test_integer_config_value_given_a_fraction_is_refused_naming_the_key(tmp_path, capsys):
    """Reason: engine_vars are verbatim; a fraction for an integer deck variable (steps) is named by key."""
    cfg = bad_config(tmp_path, {"scenes": {"hopper": {"engine_vars": {"lammps": {"steps_grow": 8000.5}}}}})
    rc, err = configcheck_main(capsys, "--config", cfg, "--preset", "tiny")
    assert rc == 1 and "presets.tiny.scenes.hopper.engine_vars.lammps.steps_grow" in err and "integer" in err


@pytest.mark.parametrize("deck", DECKS, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_every_deck_variable_has_a_kind_its_default_satisfies(deck):
    """Reason: the kind is declared in one place per variable (default's form or a {kind} tag); every
    deck must parse, and every default must be of its own kind."""
    declared = deckvars.declared(deck, ROOT / "inputs")
    assert len(declared) >= 5
    for var in declared.values():
        assert var.kind in deckvars.KINDS, var
        assert deckvars.check_value(var.kind, var.default) is None, var


@pytest.mark.parametrize("deck", DECKS, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_no_deck_hands_a_variable_to_a_shell(deck):
    """Reason: no deck variable names an executable and no `shell` line of any deck (or the repository
    files it includes) substitutes a variable: the only command is the launcher's ./make_geometry."""
    declared = deckvars.declared(deck, ROOT / "inputs")
    assert "python" not in declared
    files = {Path(v.path) for v in declared.values()} | {deck}
    for f in files:
        for k, line in enumerate(f.read_text().splitlines(), start=1):
            code = line.split("#", 1)[0].strip()
            if code.startswith("shell "):
                assert "$" not in code, f"{f}:{k}: {line}"
                assert code.split()[1] in ("rm", "./make_geometry", "mkdir"), f"{f}:{k}: {line}"


def test_geometry_tool_runs_the_generator_with_the_launchers_python(tmp_path):
    """Reason: the launcher writes ./make_geometry (quoted paths, arguments passed through) for the decks."""
    tool = launcher.write_geometry_tool(tmp_path)
    res = subprocess.run([str(tool), "shear", "--help"], cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert res.returncode == 0 and "--phi" in res.stdout
    assert f"exec {sys.executable}" in tool.read_text() or f"exec '{sys.executable}'" in tool.read_text()


# ===================================================== class 2: publishing that could lose or mix results
def _sets(tmp_path):
    """An old published set (dest) and a complete new one (new), as the publishers build them."""
    dest, new = tmp_path / "dest", tmp_path / "dest.tmp-1"
    for folder, tag in ((dest, "old"), (new, "new")):
        folder.mkdir()
        for name in ("particles.parquet", "contacts.parquet", "cdfs.csv", "summary.json"):
            (folder / name).write_text(f"{tag} {name}\n")
    return dest, new


def test_swap_fallback_interrupted_between_renames_is_recovered_to_the_old_set(tmp_path, monkeypatch):
    """Reason: `rmtree(out)` then `replace(tmp, out)` left no result when killed between the two; now the
    old set is only renamed aside, and the next publisher puts it back untouched."""
    dest, new = _sets(tmp_path)
    before = tree(dest)
    monkeypatch.setattr(atomic, "_exchange", lambda a, b: False)      # a kernel without RENAME_EXCHANGE

    def killed():
        raise KeyboardInterrupt("killed between the renames")
    monkeypatch.setattr(atomic, "_between_renames", killed)
    with pytest.raises(KeyboardInterrupt):
        atomic.swap_in(new, dest)
    assert not dest.exists() and len(atomic.old_copies(dest)) == 1
    assert atomic.recover(dest) is not None
    assert tree(dest) == before and not atomic.old_copies(dest)


def test_swap_with_exchange_leaves_the_whole_new_set_and_no_old_copy(tmp_path):
    """Reason: with RENAME_EXCHANGE the swap is one step: every file is the new one afterwards."""
    dest, new = _sets(tmp_path)
    expected = tree(new)
    atomic.swap_in(new, dest)
    assert tree(dest) == expected and not new.exists() and not atomic.old_copies(dest)


def test_sigkill_between_the_renames_never_loses_the_old_set(tmp_path):
    """Reason: a real SIGKILL of a publishing process inside its most fragile window (fallback path)."""
    dest, new = _sets(tmp_path)
    before = tree(dest)
    script = (f"import sys, time; sys.path.insert(0, {str(ROOT)!r})\n"
              "from pathlib import Path\nfrom postproc import atomic\n"
              "atomic._exchange = lambda a, b: False\n"
              "atomic._between_renames = lambda: (print('between', flush=True), time.sleep(60))\n"
              f"atomic.swap_in(Path({str(new)!r}), Path({str(dest)!r}))\n")
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "between"
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    atomic.recover(dest)
    assert tree(dest) == before


def test_postproc_failure_while_publishing_keeps_the_previous_set_whole(tmp_path, monkeypatch, previous):
    """Reason: postproc moved its four outputs one at a time; a failure in between mixed old and new.
    Now a failure anywhere before the swap leaves the previous four files untouched."""
    from postproc import pipeline
    out, before = previous

    def fail(new, dest):
        raise OSError(28, "No space left on device", str(dest))
    monkeypatch.setattr(atomic, "swap_in", fail)
    with pytest.raises(OSError):
        pipeline.analyse([str(FIX / "pairs.dump")], [str(FIX / "atoms.dump")], out, pipeline.Options(layout="lammps", n_boot=20))
    assert tree(out) == before
    assert not [p for p in out.parent.iterdir() if atomic.is_scratch(p.name)]


def test_postproc_killed_between_renames_is_recovered_whole(tmp_path, monkeypatch, previous):
    """Reason: the output folder is swapped as a whole; an interruption in the fallback swap is recovered
    by the next analysis to exactly the previous set (never new parquet beside an old summary)."""
    from postproc import pipeline
    out, before = previous
    monkeypatch.setattr(atomic, "_exchange", lambda a, b: False)

    def killed():
        raise KeyboardInterrupt
    monkeypatch.setattr(atomic, "_between_renames", killed)
    with pytest.raises(KeyboardInterrupt):
        pipeline.analyse([str(FIX / "pairs.dump")], [str(FIX / "atoms.dump")], out,
                         pipeline.Options(layout="lammps", n_boot=20, case="new"))
    atomic.recover(out)
    assert tree(out) == before


def test_postproc_bad_dump_keeps_the_previous_set(tmp_path, capsys, previous):
    """Reason: a failed analysis (second snapshot truncated) exits 2 naming the line; the previous
    analysis in --out stays byte-identical."""
    out, before = previous
    d = fixture_copy(tmp_path)
    lines = (d / "pairs.dump").read_text().splitlines(keepends=True)
    (d / "pairs.dump").write_text("".join(lines[:-1]))
    rc, err = postproc(capsys, "analyse", "--pairs", d / "pairs.dump", "--atoms", d / "atoms.dump", "--out", out)
    assert rc == 2 and "snapshot 1" in err and "line" in err and "truncated" in err
    assert tree(out) == before


def _publish(args):
    return subprocess.run([sys.executable, str(ROOT / "rules" / "scripts" / "publish.py"), *map(str, args)],
                          capture_output=True, text=True, timeout=60)


def test_publish_failed_command_keeps_the_previous_outputs(tmp_path):
    """Reason: publish.py moved files one by one; a failed command must change none of them."""
    dest = tmp_path / "analysis"
    dest.mkdir()
    (dest / "a.csv").write_text("old a")
    (dest / "b.json").write_text("old b")
    before = tree(dest)
    scratch = dest / ".scratch"
    res = _publish(["--scratch", scratch, "--put", "a.csv", dest / "a.csv", "--put", "b.json", dest / "b.json", "--",
                    sys.executable, "-c", "import sys; open(sys.argv[1] + '/a.csv', 'w').write('new'); sys.exit(3)",
                    "{scratch}"])
    assert res.returncode == 3 and "exit code 3" in res.stderr
    assert {k: v for k, v in tree(dest).items() if not k.startswith(".scratch")} == before


def test_publish_missing_output_publishes_nothing(tmp_path):
    """Reason: a command that wrote only one of two outputs must not publish half a set."""
    dest = tmp_path / "analysis"
    dest.mkdir()
    (dest / "a.csv").write_text("old a")
    (dest / "b.json").write_text("old b")
    before = tree(dest)
    res = _publish(["--scratch", dest / ".scratch", "--put", "a.csv", dest / "a.csv", "--put", "b.json", dest / "b.json",
                    "--", sys.executable, "-c", "import sys; open(sys.argv[1] + '/a.csv', 'w').write('new')", "{scratch}"])
    assert res.returncode == 1 and "b.json" in res.stderr
    assert {k: v for k, v in tree(dest).items() if not k.startswith(".scratch")} == before


def test_publish_success_replaces_the_whole_set_and_keeps_other_files(tmp_path):
    """Reason: the set is swapped as a folder: both outputs new, an unrelated file of the folder kept."""
    dest = tmp_path / "analysis"
    dest.mkdir()
    (dest / "a.csv").write_text("old a")
    (dest / "notes.txt").write_text("keep me")
    res = _publish(["--scratch", dest / ".scratch", "--put", "a.csv", dest / "a.csv", "--put", "b.json", dest / "b.json",
                    "--", sys.executable, "-c",
                    "import sys; [open(sys.argv[1] + '/' + n, 'w').write('new ' + n) for n in ('a.csv', 'b.json')]",
                    "{scratch}"])
    assert res.returncode == 0, res.stderr
    assert tree(dest) == {"a.csv": b"new a.csv", "b.json": b"new b.json", "notes.txt": b"keep me"}


def test_publish_refuses_outputs_in_two_folders(tmp_path):
    """Reason: one set is published by one folder swap; outputs spread over folders cannot be, so refuse."""
    res = _publish(["--scratch", tmp_path / "s", "--put", "a", tmp_path / "x" / "a", "--put", "b", tmp_path / "y" / "b",
                    "--", sys.executable, "-c", "pass"])
    assert res.returncode == 2 and "folders" in res.stderr
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()


@pytest.mark.engine
def test_run_py_killed_during_the_run_keeps_the_previous_run_and_the_next_run_cleans_up(tmp_path):
    """Reason: SIGKILL of run.py while the engine runs: the previous good run is untouched; the next
    run removes the dead scratch folder and publishes."""
    out = tmp_path / "sim"
    launcher.run_deck("lammps", "collision", out, {"shift": "1.5"}, deck=probe_deck(tmp_path), quiet=True)
    before = tree(out)
    slow = probe_deck(tmp_path, 'print "PROBE_SLEEPING"\nshell sleep 60\nprint DECK_DONE\n', "in.slow")
    proc = subprocess.Popen([sys.executable, str(ROOT / "inputs" / "run.py"), "--engine", "lammps", "--scene", "x",
                             "--deck", slow, "--out", out], stdout=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.time() + 60
    for line in proc.stdout:
        if "PROBE_SLEEPING" in line or time.time() > deadline:
            break
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    assert tree(out) == before
    assert len(list(tmp_path.glob("sim.tmp-*"))) == 1
    launcher.run_deck("lammps", "collision", out, {"shift": "2.5"}, deck=probe_deck(tmp_path), quiet=True)
    assert json.loads((out / "meta.json").read_text())["variables"] == {"shift": "2.5"}
    assert not list(tmp_path.glob("sim.tmp-*")) and not list(tmp_path.glob("sim.old-*"))


@pytest.mark.engine
def test_run_py_publish_failure_keeps_the_previous_run(tmp_path, monkeypatch):
    """Reason: a failure at the moment of publishing (injected) must leave the previous run whole."""
    out = tmp_path / "sim"
    launcher.run_deck("lammps", "collision", out, {"shift": "1.5"}, deck=probe_deck(tmp_path), quiet=True)
    before = tree(out)

    def fail(new, dest):
        raise OSError(28, "No space left on device", str(dest))
    monkeypatch.setattr(atomic, "swap_in", fail)
    with pytest.raises(OSError):
        launcher.run_deck("lammps", "collision", out, {"shift": "2.5"}, deck=probe_deck(tmp_path), quiet=True)
    assert tree(out) == before
