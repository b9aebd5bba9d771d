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

from inputs import deckvars
from inputs import run as launcher
from postproc import atomic
from rules.scripts import configcheck, workflow_lib

ROOT = Path(__file__).resolve().parents[1]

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
    assert (
        main(
            [
                "analyse",
                "--pairs",
                str(FIX / "pairs.dump"),
                "--atoms",
                str(FIX / "atoms.dump"),
                "--out",
                str(d),
                "--n-boot",
                "20",
            ]
        )
        == 0
    )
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


def _drop_file_capabilities():
    """In the child, before exec: drop CAP_DAC_OVERRIDE and CAP_DAC_READ_SEARCH from the bounding set, so
    that file permissions bind root as they bind any user (prctl PR_CAPBSET_DROP)."""
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    for cap in (1, 2):
        if libc.prctl(24, cap, 0, 0, 0) != 0:
            raise OSError(ctypes.get_errno(), "prctl(PR_CAPBSET_DROP)")


def unprivileged(cmd, **kw) -> subprocess.CompletedProcess:
    """Run ``cmd`` with file permissions enforced (as root: without the capabilities that bypass them)."""
    extra = {"preexec_fn": _drop_file_capabilities} if os.geteuid() == 0 else {}
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1", "PYTHONPATH": f"{ROOT}{os.pathsep}{ROOT / 'inputs'}"}
    return subprocess.run(
        [str(c) for c in cmd], cwd=ROOT, env=env, capture_output=True, text=True, timeout=180, **extra, **kw
    )


def snakemake(args, workdir, timeout=240):
    proc = subprocess.run(
        SNAKEMAKE + ["-d", str(workdir)] + [str(a) for a in args], capture_output=True, text=True, timeout=timeout
    )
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
    rc, out = snakemake(
        ["--cores", "1", "--config", "preset=tiny", "--configfile", ROOT / "config.yaml", extra], tmp_path / "wd"
    )
    assert rc != 0 and "presets.tiny.resources.lammps.mpi" in out, out[-3000:]
    assert not marker.exists() and not (tmp_path / "wd" / "results").exists()


def test_simulate_command_is_an_argument_list_with_the_launcher_as_one_word():
    """Reason: the rule's command is built as a list; the launcher is one argument that run.py splits."""
    C = configcheck.resolve(
        configcheck.deep_merge(CONFIG, {"presets": {"tiny": {"resources": {"lammps": {"mpi": "srun --mpi=pmi2"}}}}}),
        "tiny",
    )
    params = NS(
        engine="lammps",
        scene="shear",
        launcher=workflow_lib.launcher(C, "lammps"),
        deck_vars=workflow_lib.var_args(C, "lammps", "shear", 1),
    )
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


@pytest.mark.parametrize(
    "value,bad",
    [
        ("mpiexec $(touch {m})", "$(touch"),
        ("mpiexec; touch {m}", "mpiexec;"),
        ("mpiexec `touch {m}`", "`touch"),
        ("mpiexec | touch {m}", "|"),
    ],
)
def test_launcher_with_shell_syntax_is_refused_by_run_py(tmp_path, capsys, previous_run, value, bad):
    """Reason: run.py splits --launcher into words; a word a shell would act on is refused, nothing runs."""
    out, before = previous_run
    marker = tmp_path / "PWNED"
    rc, err = run_py(
        capsys, "--engine", "lammps", "--scene", "shear", "--out", out, "--launcher", value.format(m=marker)
    )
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
    rc, err = run_py(
        capsys, "--engine", "liggghts", "--scene", "hopper", "--out", out, "--var", "python", f"python3; touch {marker}"
    )
    assert rc == 1 and "--var python" in err and "declares no such variable" in err
    assert not marker.exists() and tree(out) == before


def test_python_engine_var_with_a_command_is_refused_by_the_config_check(tmp_path, capsys):
    """Reason: engine_vars.liggghts.python passed every check and reached the deck's shell line."""
    marker = tmp_path / "PWNED"
    cfg = bad_config(
        tmp_path, {"scenes": {"hopper": {"engine_vars": {"liggghts": {"python": f"python3; touch {marker}"}}}}}
    )
    rc, err = configcheck_main(capsys, "--config", cfg, "--preset", "tiny")
    assert rc == 1 and "presets.tiny.scenes.hopper.engine_vars.liggghts.python" in err
    assert not marker.exists()


def test_value_with_blanks_cannot_become_geometry_arguments(tmp_path, capsys, previous_run):
    """Reason: a phi of "0.82 --out DIR" became extra arguments of make_geometry.py inside the deck."""
    out, before = previous_run
    elsewhere = tmp_path / "elsewhere"
    rc, err = run_py(
        capsys, "--engine", "liggghts", "--scene", "shear", "--out", out, "--var", "phi", f"0.82 --out {elsewhere}"
    )
    assert rc == 1 and "phi" in err and "number" in err and "in.shear" in err
    assert not elsewhere.exists() and tree(out) == before


def test_engine_var_with_blanks_is_refused_by_the_config_check_naming_the_key(tmp_path, capsys):
    """Reason: engine_vars are free-form in the schema; the deck kind check names the config key."""
    cfg = bad_config(tmp_path, {"scenes": {"hopper": {"engine_vars": {"liggghts": {"seed_phi": "0.45 --out /tmp/x"}}}}})
    rc, err = configcheck_main(capsys, "--config", cfg, "--preset", "tiny")
    assert rc == 1 and "presets.tiny.scenes.hopper.engine_vars.liggghts.seed_phi" in err and "number" in err


@pytest.mark.parametrize(
    "name,value,kind",
    [
        ("n_particles", "5000.5", "integer"),
        ("psi", "${kn}", "number"),
        ("psi", "$(v_kn)", "number"),
        ("seed_style", "random print", "word"),
        ("allow_large_timestep", "maybe", "boolean"),
        ("psi", "nan", "number"),
        ("psi", "inf", "number"),
    ],
)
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
    monkeypatch.setattr(atomic, "_exchange", lambda a, b: False)  # a kernel without RENAME_EXCHANGE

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
    script = (
        f"import sys, time; sys.path.insert(0, {str(ROOT)!r})\n"
        "from pathlib import Path\nfrom postproc import atomic\n"
        "atomic._exchange = lambda a, b: False\n"
        "atomic._between_renames = lambda: (print('between', flush=True), time.sleep(60))\n"
        f"atomic.swap_in(Path({str(new)!r}), Path({str(dest)!r}))\n"
    )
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
        pipeline.analyse(
            [str(FIX / "pairs.dump")], [str(FIX / "atoms.dump")], out, pipeline.Options(layout="lammps", n_boot=20)
        )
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
        pipeline.analyse(
            [str(FIX / "pairs.dump")],
            [str(FIX / "atoms.dump")],
            out,
            pipeline.Options(layout="lammps", n_boot=20, case="new"),
        )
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
    return subprocess.run(
        [sys.executable, str(ROOT / "rules" / "scripts" / "publish.py"), *map(str, args)],
        capture_output=True,
        text=True,
        timeout=60,
    )


def test_publish_failed_command_keeps_the_previous_outputs(tmp_path):
    """Reason: publish.py moved files one by one; a failed command must change none of them."""
    dest = tmp_path / "analysis"
    dest.mkdir()
    (dest / "a.csv").write_text("old a")
    (dest / "b.json").write_text("old b")
    before = tree(dest)
    scratch = dest / ".scratch"
    res = _publish(
        [
            "--scratch",
            scratch,
            "--put",
            "a.csv",
            dest / "a.csv",
            "--put",
            "b.json",
            dest / "b.json",
            "--",
            sys.executable,
            "-c",
            "import sys; open(sys.argv[1] + '/a.csv', 'w').write('new'); sys.exit(3)",
            "{scratch}",
        ]
    )
    assert res.returncode == 3 and "exit code 3" in res.stderr
    assert {k: v for k, v in tree(dest).items() if not k.startswith(".scratch")} == before


def test_publish_missing_output_publishes_nothing(tmp_path):
    """Reason: a command that wrote only one of two outputs must not publish half a set."""
    dest = tmp_path / "analysis"
    dest.mkdir()
    (dest / "a.csv").write_text("old a")
    (dest / "b.json").write_text("old b")
    before = tree(dest)
    res = _publish(
        [
            "--scratch",
            dest / ".scratch",
            "--put",
            "a.csv",
            dest / "a.csv",
            "--put",
            "b.json",
            dest / "b.json",
            "--",
            sys.executable,
            "-c",
            "import sys; open(sys.argv[1] + '/a.csv', 'w').write('new')",
            "{scratch}",
        ]
    )
    assert res.returncode == 1 and "b.json" in res.stderr
    assert {k: v for k, v in tree(dest).items() if not k.startswith(".scratch")} == before


def test_publish_success_replaces_the_whole_set_and_keeps_other_files(tmp_path):
    """Reason: the set is swapped as a folder: both outputs new, an unrelated file of the folder kept."""
    dest = tmp_path / "analysis"
    dest.mkdir()
    (dest / "a.csv").write_text("old a")
    (dest / "notes.txt").write_text("keep me")
    res = _publish(
        [
            "--scratch",
            dest / ".scratch",
            "--put",
            "a.csv",
            dest / "a.csv",
            "--put",
            "b.json",
            dest / "b.json",
            "--",
            sys.executable,
            "-c",
            "import sys; [open(sys.argv[1] + '/' + n, 'w').write('new ' + n) for n in ('a.csv', 'b.json')]",
            "{scratch}",
        ]
    )
    assert res.returncode == 0, res.stderr
    assert tree(dest) == {"a.csv": b"new a.csv", "b.json": b"new b.json", "notes.txt": b"keep me"}


def test_publish_refuses_outputs_in_two_folders(tmp_path):
    """Reason: one set is published by one folder swap; outputs spread over folders cannot be, so refuse."""
    res = _publish(
        [
            "--scratch",
            tmp_path / "s",
            "--put",
            "a",
            tmp_path / "x" / "a",
            "--put",
            "b",
            tmp_path / "y" / "b",
            "--",
            sys.executable,
            "-c",
            "pass",
        ]
    )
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
    proc = subprocess.Popen(
        [
            sys.executable,
            str(ROOT / "inputs" / "run.py"),
            "--engine",
            "lammps",
            "--scene",
            "x",
            "--deck",
            slow,
            "--out",
            out,
        ],
        stdout=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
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


# ===================================================== class 3: physically impossible dumps
# chain fixture (LAMMPS layout): pairs.dump rows 10-19 are snapshot 0 (line 10: contact 1-2, d = x_i - x_j
# = (-0.999, 0, 0), radii 0.5 so R_i + R_j = 1.0); atoms.dump rows 10-21 are its 12 particles
def analyse_bad(capsys, d, out, *extra):
    return postproc(capsys, "analyse", "--pairs", d / "pairs.dump", "--atoms", d / "atoms.dump", "--out", out, *extra)


def test_non_integer_pair_id_is_refused_not_truncated(tmp_path, capsys, previous):
    """Reason: id 22.5 was truncated to 22 in the pair file (the particle file already checked its ids)."""
    out, before = previous
    d = fixture_copy(tmp_path)
    edit_line(d / "pairs.dump", 12, "3.5 4 -0.999 0 0 -10 0 0 0 -0 -0")
    rc, err = analyse_bad(capsys, d, out)
    assert rc == 2 and "pairs.dump, snapshot 0 (timestep 0), line 12" in err and "non-integer particle id 3.5" in err
    assert tree(out) == before


def test_non_integer_second_pair_id_is_refused(tmp_path, capsys, previous):
    """Reason: the same for the id_j column (named in the message)."""
    out, before = previous
    d = fixture_copy(tmp_path)
    edit_line(d / "pairs.dump", 10, "1 2.0001 -0.999 0 0 -10 0 0 0 -0 -0")
    rc, err = analyse_bad(capsys, d, out)
    assert rc == 2 and "line 10" in err and "id_j" in err
    assert tree(out) == before


def test_lammps_branch_far_longer_than_the_radii_is_refused(tmp_path, capsys, previous):
    """Reason: a LAMMPS branch vector of 5 d_p between two grains of R = 0.5 (R_i + R_j = 1) cannot be a contact."""
    out, before = previous
    d = fixture_copy(tmp_path)
    edit_line(d / "pairs.dump", 11, "2 3 -5.0 0 0 -10 0 0 0 -0 -0")
    rc, err = analyse_bad(capsys, d, out)
    assert rc == 2 and "line 11" in err and "5 apart" in err and "R_i + R_j = 1" in err
    assert tree(out) == before


def test_branch_within_the_stated_tolerance_is_accepted(tmp_path, capsys):
    """Reason: the stated tolerance is 1 % of R_i + R_j (dump rounding); 0.5 % beyond it passes."""
    d = fixture_copy(tmp_path)
    edit_line(d / "pairs.dump", 11, "2 3 -1.005 0 0 -10 0 0 0 -0 -0")
    rc, err = analyse_bad(capsys, d, tmp_path / "ok", "--n-boot", "5")
    assert rc == 0, err


def _liggghts_case(tmp_path, far: float):
    """Three grains (R 0.5) in a row; contacts 1-2 (touching) and 2-3, grain 3 moved to x = 1 + far."""
    import cases  # tests/fixtures/postproc (on sys.path via conftest-free insert below)

    pos = np.array([[0.0, 0.0], [0.99, 0.0], [0.99 + far, 0.0]])
    return cases.write_case(tmp_path / "lig", pos, 0.5, [[0, 1], [1, 2]], [[-1.0, 0, 0], [-1.0, 0, 0]])


sys.path.insert(0, str(ROOT / "tests" / "fixtures" / "postproc"))


def test_liggghts_pair_between_grains_8_dp_apart_is_refused(tmp_path, capsys, previous):
    """Reason: a LIGGGHTS pair between grains 8 d_p apart changed the statistics without a word."""
    out, before = previous
    pairs, atoms = _liggghts_case(tmp_path, 8.0)
    rc, err = postproc(capsys, "analyse", "--pairs", pairs, "--atoms", atoms, "--out", out)
    assert rc == 2 and "pairs.dump, snapshot 0 (timestep 0), line 11" in err and "8 apart" in err
    assert tree(out) == before


def test_duplicated_contact_row_is_refused(tmp_path, capsys, previous):
    """Reason: the same contact twice counts its force twice in both particles' stress."""
    out, before = previous
    d = fixture_copy(tmp_path)
    lines = (d / "pairs.dump").read_text().splitlines(keepends=True)
    lines[3] = "11\n"  # one more row declared
    lines.insert(14, lines[11])  # line 12 (contact 3-4) again as line 15
    (d / "pairs.dump").write_text("".join(lines))
    rc, err = analyse_bad(capsys, d, out)
    assert rc == 2 and "line 15" in err and "contact 3-4 appears again (first at line 12)" in err
    assert tree(out) == before


def test_duplicated_contact_in_reversed_order_is_refused(tmp_path, capsys, previous):
    """Reason: (j, i) is the same contact as (i, j)."""
    out, before = previous
    d = fixture_copy(tmp_path)
    lines = (d / "pairs.dump").read_text().splitlines(keepends=True)
    lines[3] = "11\n"
    lines.insert(19, "4 3 0.999 0 0 10 0 0 0 -0 -0\n")
    (d / "pairs.dump").write_text("".join(lines))
    rc, err = analyse_bad(capsys, d, out)
    assert rc == 2 and "line 20" in err and "appears again (first at line 12)" in err
    assert tree(out) == before


@pytest.mark.parametrize(
    "row,text,what",
    [
        (6, "50 -50", "inverted box along x"),
        (7, "3 3", "zero-width box along y"),
        (8, "0.5 -0.5", "inverted box along z"),
        (6, "-50 nan", "non-finite x box bounds"),
    ],
)
def test_inverted_zero_width_or_nonfinite_box_is_refused(tmp_path, capsys, previous, row, text, what):
    """Reason: an inverted or zero-width box makes every minimum image wrong; the BOX BOUNDS line is named."""
    out, before = previous
    d = fixture_copy(tmp_path)
    edit_line(d / "atoms.dump", row, text)
    rc, err = analyse_bad(capsys, d, out)
    assert rc == 2 and f"atoms.dump, snapshot 0 (timestep 0), line {row}" in err and what in err
    assert tree(out) == before


@pytest.mark.parametrize("parser", ["c", "pyarrow"])
def test_header_count_of_1e12_is_refused_before_allocating(tmp_path, capsys, previous, monkeypatch, parser):
    """Reason: a row count of 10^12 made the compiled parser allocate ~10^14 bytes (MemoryError
    traceback); both parsers refuse it from the file's size, naming the count's line."""
    from postproc import readers

    if parser == "pyarrow":
        monkeypatch.setattr(readers, "_COMPILED", None)
    elif readers._COMPILED is None:
        pytest.skip("compiled parser not built")
    out, before = previous
    d = fixture_copy(tmp_path)
    edit_line(d / "pairs.dump", 4, "1000000000000")
    rc, err = analyse_bad(capsys, d, out)
    assert rc == 2 and "pairs.dump, snapshot 0 (timestep 0), line 4" in err and "1000000000000 rows" in err
    assert tree(out) == before


@pytest.mark.parametrize("text", ["2.5", "-3", "inf", "nan", "ten"])
def test_bad_header_count_is_refused(tmp_path, capsys, previous, text):
    """Reason: int(float('2.5')) silently gave 2 rows and 'inf' raised OverflowError (a traceback)."""
    out, before = previous
    d = fixture_copy(tmp_path)
    edit_line(d / "pairs.dump", 4, text)
    rc, err = analyse_bad(capsys, d, out)
    assert rc == 2 and "line 4" in err and "bad count" in err
    assert tree(out) == before


def test_bad_timestep_is_refused(tmp_path, capsys, previous):
    """Reason: a timestep of 'inf' raised OverflowError through int(float(...))."""
    out, before = previous
    d = fixture_copy(tmp_path)
    edit_line(d / "atoms.dump", 2, "inf")
    rc, err = analyse_bad(capsys, d, out)
    assert rc == 2 and "atoms.dump, snapshot 0, line 2" in err and "bad timestep" in err
    assert tree(out) == before


def test_fcf_pair_of_distant_grains_is_refused(tmp_path, capsys):
    """Reason: the Force Chain Finder layout keeps the tool's one-axis periodic fix-up for its branch, but a
    pair that does not touch even by minimum image is refused as in the other layouts."""
    import cases

    pos = np.array([[0.0, 0.0], [0.99, 0.0], [9.0, 0.0]])
    pairs, atoms = cases.write_case(tmp_path / "fcf", pos, 0.5, [[0, 1], [1, 2]], [[-1.0, 0, 0], [-1.0, 0, 0]])
    rc, err = postproc(
        capsys, "analyse", "--layout", "fcf", "--pairs", pairs, "--atoms", atoms, "--out", tmp_path / "o"
    )
    assert rc == 2 and "line 11" in err and "do not touch" in err
    assert not (tmp_path / "o").exists()


# ===================================================== class 4: values that pass but are wrong
@pytest.mark.parametrize(
    "override,key",
    [
        ({"physics": {"mu": float("nan")}}, "presets.tiny.physics.mu"),
        ({"physics": {"dt_frac": float("nan")}}, "presets.tiny.physics.dt_frac"),
        ({"physics": {"gn_hat": float("nan")}}, "presets.tiny.physics.gn_hat"),
        ({"scenes": {"shear": {"phi": float("nan")}}}, "presets.tiny.scenes.shear.phi"),
        ({"cases": {"hopper30": {"vars": {"psi": float("nan")}}}}, "presets.tiny.cases.hopper30.vars.psi"),
        ({"ifc": {"step": float("inf")}}, "presets.tiny.ifc.step"),
        (
            {"scenes": {"hopper": {"engine_vars": {"lammps": {"seed_phi": float("-inf")}}}}},
            "presets.tiny.scenes.hopper.engine_vars.lammps.seed_phi",
        ),
    ],
)
def test_nonfinite_config_value_is_refused_naming_the_key(tmp_path, capsys, override, key):
    """Reason: jsonschema lets NaN through number bounds (every comparison with NaN is false)."""
    rc, err = configcheck_main(capsys, "--config", bad_config(tmp_path, override), "--preset", "tiny")
    assert rc == 1 and key in err and "not a finite number" in err


def test_nonfinite_value_is_refused_by_the_schema_validator_too():
    """Reason: the config's JSON-schema validator's 'number' excludes NaN and infinities, whatever the walker does."""
    v = configcheck.Validator({"type": "number", "minimum": 0})
    assert not v.is_valid(float("nan")) and not v.is_valid(float("inf")) and v.is_valid(0.5)


@pytest.mark.workflow
def test_nan_in_the_config_stops_the_workflow_naming_the_key(tmp_path):
    """Reason: NaN reached the engines, which failed later, not by key; now the workflow refuses at start-up."""
    extra = tmp_path / "nan.yaml"
    extra.write_text("presets:\n  tiny:\n    physics: {mu: .nan}\n")
    rc, out = snakemake(
        ["--cores", "1", "--config", "preset=tiny", "--configfile", ROOT / "config.yaml", extra], tmp_path / "wd"
    )
    assert rc != 0 and "presets.tiny.physics.mu" in out and "not a finite number" in out, out[-3000:]
    assert not (tmp_path / "wd" / "results").exists()


@pytest.mark.parametrize("value,why", [("nan", "not a finite number"), ("-1", "negative"), ("inf", "not a finite")])
def test_mu_nan_or_negative_is_refused_by_the_cli(capsys, previous, value, why):
    """Reason: `--mu nan` wrote invalid JSON (NaN) and `--mu -1` was accepted."""
    out, before = previous
    rc, err = postproc(
        capsys, "analyse", "--pairs", FIX / "pairs.dump", "--atoms", FIX / "atoms.dump", "--out", out, "--mu", value
    )
    assert rc == 2 and "--mu" in err and why in err
    assert tree(out) == before


def test_mu_nan_is_refused_by_the_options_too():
    """Reason: the library path (Options) refuses what the CLI refuses."""
    from postproc.pipeline import Options

    with pytest.raises(ValueError, match="--mu"):
        Options(mu=float("nan")).resolved()


def _ifc_table(path, drop_last_values=False, constraint="both"):
    """An IFC-shaped table (uniform-beta curves dressed as the model's; a stand-in, not the model's values)."""
    import pandas as pd

    from postproc import cdfs

    rows = []
    e = np.arange(0, 91, 1.0)
    for q in ("delta", "alpha", "beta"):
        F = cdfs.uniform_beta_cdf(q, e[1:])
        rows.append(
            pd.DataFrame(
                {
                    "constraint": constraint,
                    "quantity": q,
                    "bin_lo": e[:-1],
                    "bin_hi": e[1:],
                    "pdf": np.diff(np.r_[0, F]),
                    "cdf": F,
                }
            )
        )
    a = np.linspace(-3, 3, 61)
    rows.append(
        pd.DataFrame(
            {
                "constraint": constraint,
                "quantity": "A",
                "bin_lo": a[:-1],
                "bin_hi": a[1:],
                "pdf": 1 / 6,
                "cdf": (a[1:] + 3) / 6,
            }
        )
    )
    text = pd.concat(rows).to_csv(index=False)
    if drop_last_values:
        text = text.rstrip("\n").rsplit(",", 2)[0] + "\n"
    Path(path).write_text(text)
    return path


@pytest.mark.parametrize(
    "make,what",
    [
        (lambda p: p, "cannot read the IFC table"),  # missing file
        (lambda p: (p.write_text("not,a\n1,2\n"), p)[1], "lacks columns"),  # wrong columns
        (lambda p: (p.write_bytes(b"\x00\xff\xfe garbage"), p)[1], "IFC table"),  # not text
        (lambda p: _ifc_table(p, drop_last_values=True), "line 331"),  # truncated mid-row
        # (header on line 1, then 3 x 90 angle rows and 60 A rows: the last row is line 1 + 330 = 331)
        (lambda p: _ifc_table(p, constraint="none"), "constraint 'both'"),  # no 'both' rows
    ],
)
def test_missing_or_malformed_ifc_table_is_an_error_naming_the_file(tmp_path, capsys, previous, make, what):
    """Reason: a missing or malformed --ifc exited 0 with the KS distances silently null."""
    out, before = previous
    ifc_csv = make(tmp_path / "distributions.csv")
    rc, err = postproc(
        capsys, "analyse", "--pairs", FIX / "pairs.dump", "--atoms", FIX / "atoms.dump", "--out", out, "--ifc", ifc_csv
    )
    assert rc == 2 and "distributions.csv" in err and what in err, err
    assert tree(out) == before


def test_analysis_without_ifc_still_works(tmp_path, capsys):
    """Reason: --ifc stays optional: without it the KS distances to IFC are left out, with a note."""
    rc, err = postproc(
        capsys,
        "analyse",
        "--pairs",
        FIX / "pairs.dump",
        "--atoms",
        FIX / "atoms.dump",
        "--out",
        tmp_path / "o",
        "--n-boot",
        "5",
    )
    assert rc == 0, err
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert "unavailable" in s["ifc"] and s["quantities"]["alpha"]["ks_ifc_both"] is None


@pytest.mark.parametrize(
    "step,what", [("inf", "not a finite number"), ("nan", "not a finite number"), ("-inf", "not a finite number")]
)
def test_ifc_nonfinite_step_is_refused(tmp_path, capsys, step, what):
    """Reason: `python -m ifc --step inf` exited 0 with no configurations."""
    out = tmp_path / "ifc"
    out.mkdir()
    (out / "summary.json").write_text("{}\n")
    before = tree(out)
    rc, err = ifc(capsys, f"--step={step}", "--out", out, "--no-figures")
    assert rc == 2 and "--step" in err and what in err
    assert tree(out) == before


def test_ifc_step_without_any_configuration_is_refused(tmp_path, capsys):
    """Reason: a step of 360 gives grids with no admissible configuration; numbers of empty sets were
    written as if they were results (alpha50 = 90)."""
    out = tmp_path / "ifc"
    out.mkdir()
    (out / "summary.json").write_text("{}\n")
    before = tree(out)
    rc, err = ifc(capsys, "--step", "360", "--out", out, "--no-figures")
    assert rc == 2 and "--step 360" in err and "no admissible configuration" in err
    assert tree(out) == before


def test_var_the_deck_does_not_declare_is_refused_with_close_matches(capsys, previous_run):
    """Reason: a typo (`spi` for `psi`) ran with the deck's default."""
    out, before = previous_run
    rc, err = run_py(capsys, "--engine", "lammps", "--scene", "hopper", "--out", out, "--var", "spi", "30")
    assert rc == 1 and "--var spi" in err and "in.hopper" in err and "did you mean psi" in err
    assert tree(out) == before


def test_var_inputs_dir_is_reserved_for_the_launcher(capsys, previous_run):
    """Reason: inputs_dir is where the decks include repository files from; only the launcher sets it."""
    out, before = previous_run
    rc, err = run_py(capsys, "--engine", "lammps", "--scene", "hopper", "--out", out, "--var", "inputs_dir", "/tmp")
    assert rc == 1 and "inputs_dir" in err and "launcher" in err
    assert tree(out) == before


def test_var_given_twice_is_refused(capsys, previous_run):
    """Reason: the last of two values won silently."""
    out, before = previous_run
    rc, err = run_py(
        capsys, "--engine", "lammps", "--scene", "hopper", "--out", out, "--var", "psi", "30", "--var", "psi", "45"
    )
    assert rc == 1 and "--var psi" in err and "more than once" in err
    assert tree(out) == before


@pytest.mark.parametrize("value", ["/tmp/results", "../results", "results/../../x", "-rf", "results//x"])
def test_results_dir_outside_the_working_directory_is_refused(tmp_path, capsys, value):
    """Reason: the schema says relative, but an absolute path or `..` passed its pattern."""
    rc, err = configcheck_main(capsys, "--config", bad_config(tmp_path, {"results_dir": value}), "--preset", "tiny")
    assert rc == 1 and "presets.tiny.results_dir" in err


def test_results_dir_relative_is_accepted(tmp_path, capsys):
    """Reason: the positive control of the results_dir pattern (nested relative folders pass)."""
    rc, err = configcheck_main(
        capsys, "--config", bad_config(tmp_path, {"results_dir": "results/tiny_2.b"}), "--preset", "tiny"
    )
    assert rc == 0, err


# ===================================================== class 5: messages, not tracebacks
def test_unreadable_pair_file_is_named(open_tmp):
    """Reason: an unreadable input gave a PermissionError traceback."""
    d = fixture_copy(open_tmp)
    d.chmod(0o755)
    (d / "pairs.dump").chmod(0o000)
    res = unprivileged(
        [
            sys.executable,
            "-m",
            "postproc",
            "analyse",
            "--pairs",
            d / "pairs.dump",
            "--atoms",
            d / "atoms.dump",
            "--out",
            open_tmp / "o",
        ]
    )
    assert res.returncode == 2 and "pairs.dump" in res.stderr and "ermission denied" in res.stderr, res.stderr
    assert "Traceback" not in res.stderr and not (open_tmp / "o").exists()


def test_read_only_output_folder_of_postproc_is_named_before_the_work(open_tmp):
    """Reason: a read-only output folder gave a PermissionError traceback (after the work)."""
    ro = open_tmp / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    res = unprivileged(
        [
            sys.executable,
            "-m",
            "postproc",
            "analyse",
            "--pairs",
            FIX / "pairs.dump",
            "--atoms",
            FIX / "atoms.dump",
            "--out",
            ro / "out",
        ]
    )
    assert res.returncode == 2 and f"{ro}" in res.stderr and "cannot write" in res.stderr, res.stderr
    assert "Traceback" not in res.stderr and list(ro.iterdir()) == []


def test_read_only_output_folder_of_run_py_is_named_before_the_engine(open_tmp):
    """Reason: run.py found a read-only folder only with a traceback; now before any engine starts."""
    ro = open_tmp / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    res = unprivileged(
        [sys.executable, ROOT / "inputs" / "run.py", "--engine", "lammps", "--scene", "shear", "--out", ro / "sim"]
    )
    assert res.returncode == 1 and "cannot write" in res.stderr and f"{ro}" in res.stderr, res.stderr
    assert "Traceback" not in res.stderr and list(ro.iterdir()) == []


def test_read_only_output_folder_of_ifc_is_named(open_tmp):
    """Reason: the IFC command met the same PermissionError."""
    ro = open_tmp / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    res = unprivileged([sys.executable, "-m", "ifc", "--step", "10", "--out", ro / "ifc", "--no-figures"])
    assert res.returncode == 2 and f"{ro}" in res.stderr and "ermission denied" in res.stderr, res.stderr
    assert "Traceback" not in res.stderr and list(ro.iterdir()) == []


def test_unreadable_config_file_is_named(open_tmp):
    """Reason: configcheck read the config with a bare read_text (a traceback)."""
    cfg = open_tmp / "config.yaml"
    cfg.write_text((ROOT / "config.yaml").read_text())
    cfg.chmod(0o000)
    res = unprivileged([sys.executable, ROOT / "rules" / "scripts" / "configcheck.py", "--config", cfg])
    assert res.returncode == 1 and f"{cfg}" in res.stderr and "cannot read" in res.stderr, res.stderr
    assert "Traceback" not in res.stderr


def test_postproc_out_that_is_a_file_is_refused_at_once(tmp_path, capsys):
    """Reason: --out naming an existing file gave a FileExistsError traceback."""
    out = tmp_path / "summary.txt"
    out.write_text("keep")
    rc, err = postproc(capsys, "analyse", "--pairs", FIX / "pairs.dump", "--atoms", FIX / "atoms.dump", "--out", out)
    assert rc == 2 and f"--out {out}" in err and "not a folder" in err
    assert out.read_text() == "keep"


def test_run_py_out_that_is_a_file_is_refused_before_the_simulation(tmp_path, capsys):
    """Reason: run.py found it only after the whole simulation, stranding the result in .tmp-*."""
    out = tmp_path / "sim"
    out.write_text("keep")
    t0 = time.time()
    rc, err = run_py(capsys, "--engine", "lammps", "--scene", "hopper", "--out", out)
    assert rc == 1 and f"--out {out}" in err and "not a folder" in err
    assert time.time() - t0 < 10 and out.read_text() == "keep" and not list(tmp_path.glob("sim.tmp-*"))


def test_ifc_out_that_is_a_file_is_refused(tmp_path, capsys):
    """Reason: the same for `python -m ifc`."""
    out = tmp_path / "ifc"
    out.write_text("keep")
    rc, err = ifc(capsys, "--step", "10", "--out", out, "--no-figures")
    assert rc == 2 and f"--out {out}" in err and out.read_text() == "keep"


@pytest.mark.parametrize("value", ["0", "-5", "two"])
def test_n_boot_below_one_is_refused(capsys, previous, value):
    """Reason: `--n-boot 0` raised IndexError deep in the bootstrap; negative values too."""
    out, before = previous
    rc, err = postproc(
        capsys,
        "analyse",
        "--pairs",
        FIX / "pairs.dump",
        "--atoms",
        FIX / "atoms.dump",
        "--out",
        out,
        f"--n-boot={value}",
    )
    assert rc == 2 and "--n-boot" in err
    assert tree(out) == before


def test_n_boot_below_one_is_refused_by_the_options_too():
    """Reason: the library path refuses it as well, naming the option."""
    from postproc.pipeline import Options

    with pytest.raises(ValueError, match="--n-boot"):
        Options(n_boot=0).resolved()


@pytest.mark.parametrize(
    "option,value,what",
    [
        ("--pair-keywords", "[pos, id]", "not JSON"),
        ("--pair-keywords", '{"pos": 1}', "JSON list of names"),
        ("--pair-columns", "id_i id_j", "not JSON"),
    ],
)
def test_pair_layout_option_that_is_not_a_json_list_is_named(capsys, previous, option, value, what):
    """Reason: a --pair-keywords that was not JSON gave a JSONDecodeError without the option's name."""
    out, before = previous
    rc, err = postproc(
        capsys, "analyse", "--pairs", FIX / "pairs.dump", "--atoms", FIX / "atoms.dump", "--out", out, option, value
    )
    assert rc == 2 and option in err and what in err
    assert tree(out) == before


@pytest.fixture
def comparison(tmp_path, good_analysis):
    """(analysis folder, IFC table, previous fig4.png + table, its bytes) for `postproc compare`."""
    ana = tmp_path / "analysis"
    shutil.copytree(good_analysis, ana)
    ifc_csv = _ifc_table(tmp_path / "distributions.csv")
    fig = tmp_path / "compare"
    fig.mkdir()
    (fig / "fig4.png").write_bytes(b"\x89PNG previous")
    (fig / "table.csv").write_text("case\nprevious\n")
    return ana, ifc_csv, fig, tree(fig)


def _compare(capsys, ana, ifc_csv, fig):
    return postproc(
        capsys,
        "compare",
        "--analyses",
        ana,
        "--labels",
        "x",
        "--ifc",
        ifc_csv,
        "--out",
        fig / "fig4.png",
        "--table",
        fig / "table.csv",
    )


def test_compare_on_a_cdfs_file_cut_mid_line_names_file_and_line(capsys, comparison):
    """Reason: a truncated cdfs.csv gave a traceback (or silently short curves)."""
    ana, ifc_csv, fig, before = comparison
    text = (ana / "cdfs.csv").read_text()
    (ana / "cdfs.csv").write_text(text[: len(text) // 2].rsplit(",", 2)[0] + "\n")
    rc, err = _compare(capsys, ana, ifc_csv, fig)
    assert rc == 2 and "cdfs.csv, line" in err and "truncated" in err
    assert tree(fig) == before


def test_compare_on_a_cdfs_file_cut_at_a_line_boundary_names_the_quantity(capsys, comparison):
    """Reason: a cut at a line boundary leaves valid-looking rows; the grid check finds the missing ones."""
    ana, ifc_csv, fig, before = comparison
    lines = (ana / "cdfs.csv").read_text().splitlines(keepends=True)
    (ana / "cdfs.csv").write_text("".join(lines[:300]))
    rc, err = _compare(capsys, ana, ifc_csv, fig)
    assert rc == 2 and "cdfs.csv" in err and "quantity" in err and "rows" in err
    assert tree(fig) == before


def test_compare_on_an_empty_summary_names_the_file(capsys, comparison):
    """Reason: an empty summary.json gave 'Expecting value: line 1 column 1' without the file."""
    ana, ifc_csv, fig, before = comparison
    (ana / "summary.json").write_text("")
    rc, err = _compare(capsys, ana, ifc_csv, fig)
    assert rc == 2 and "summary.json, line 1" in err and "empty" in err
    assert tree(fig) == before


def test_compare_on_a_summary_without_its_keys_names_the_key(capsys, comparison):
    """Reason: a summary of another shape gave a KeyError traceback."""
    ana, ifc_csv, fig, before = comparison
    s = json.loads((ana / "summary.json").read_text())
    del s["quantities"]["alpha"]["alpha50_deg"]
    (ana / "summary.json").write_text(json.dumps(s))
    rc, err = _compare(capsys, ana, ifc_csv, fig)
    assert rc == 2 and "summary.json" in err and "alpha50_deg" in err
    assert tree(fig) == before


def test_yaml_syntax_error_is_named_with_file_and_line_by_configcheck(tmp_path, capsys):
    """Reason: configcheck printed a yaml traceback."""
    cfg = tmp_path / "config.yaml"
    cfg.write_text("preset: tiny\npresets:\n  tiny: {results_dir: results/tiny\n  paper: {}\n")
    rc, err = configcheck_main(capsys, "--config", cfg)
    assert rc == 1 and f"{cfg}:4:" in err and "not valid YAML" in err


@pytest.mark.workflow
def test_yaml_syntax_error_is_named_with_file_and_line_by_the_workflow(tmp_path):
    """Reason: snakemake said only 'Config file is not valid JSON or YAML'; the workflow's own config
    (config.yaml beside the Snakefile) is now read first and reported with file and line."""
    repo = tmp_path / "repo"
    for name in ("Snakefile", "config.yaml"):
        shutil.copy(ROOT / name, repo / name) if repo.exists() else (
            repo.mkdir(),
            shutil.copy(ROOT / name, repo / name),
        )
    for folder in ("rules", "inputs", "postproc", "ifc"):
        shutil.copytree(ROOT / folder, repo / folder, ignore=shutil.ignore_patterns("__pycache__"))
    lines = (repo / "config.yaml").read_text().splitlines(keepends=True)
    k = next(i for i, line in enumerate(lines) if "kn_hat:" in line)
    lines[k] = lines[k].replace("kn_hat: ", "kn_hat: [")
    (repo / "config.yaml").write_text("".join(lines))
    proc = subprocess.run(
        [sys.executable, "-m", "snakemake", "-s", str(repo / "Snakefile"), "-d", str(tmp_path / "wd"), "-n"],
        capture_output=True,
        text=True,
        timeout=240,
    )
    out = proc.stdout + proc.stderr
    assert proc.returncode != 0 and f"{repo / 'config.yaml'}:" in out and "not valid YAML" in out, out[-3000:]


@pytest.mark.parametrize("step", ["1e-9", "0.01"])
def test_ifc_step_too_fine_for_the_memory_is_refused_with_the_figure(tmp_path, capsys, step):
    """Reason: `--step 1e-9` died with a numpy memory-error traceback and 0.01 tried to run; the memory is
    estimated first (measured ~900 B per grid cell: 0.01 deg = 36000^2 cells ~ 1.2 TB) and refused."""
    rc, err = ifc(capsys, "--step", step, "--out", tmp_path / "ifc", "--no-figures")
    assert rc == 2 and f"--step {float(step):g}" in err and "GB of memory" in err and "available" in err
    gb = float(err.split("needs about ")[1].split(" GB")[0])
    cells = (360 / float(step)) ** 2
    assert gb == pytest.approx((200e6 + 900 * cells) / 1e9, rel=1e-2)
    assert not (tmp_path / "ifc").exists()


def test_ifc_memory_estimate_covers_the_measured_peak():
    """Reason: the estimate must not be below what a run takes (step 1 measured at 296 MB peak RSS,
    step 0.5 at 651 MB, with --no-figures; figures of map step 0.5 add ~8 MB at step 1)."""
    from ifc.__main__ import memory_estimate

    assert memory_estimate(1.0, None) >= 0.95 * 296e6 and memory_estimate(0.5, None) >= 0.95 * 651e6
    assert memory_estimate(1.0, 0.5) >= 0.95 * 304e6


def test_missing_launcher_is_refused_before_anything_starts(tmp_path, capsys, previous_run):
    """Reason: a missing launcher gave FileNotFoundError after creating .tmp-*, with no move to .failed."""
    out, before = previous_run
    rc, err = run_py(capsys, "--engine", "lammps", "--scene", "shear", "--out", out, "--launcher", "no-such-mpirun -x")
    assert rc == 1 and "'no-such-mpirun' not found" in err
    assert tree(out) == before and not list(tmp_path.glob("sim.tmp-*")) and not list(tmp_path.glob("sim.failed"))


@pytest.mark.engine
def test_launcher_that_cannot_start_moves_the_run_to_failed(tmp_path, capsys):
    """Reason: when the program exists but cannot be started, the run is moved to .failed with the reason."""
    fake = tmp_path / "bin" / "fake-mpirun"
    fake.parent.mkdir()
    fake.write_text("#!/no/such/interpreter\n")
    fake.chmod(0o755)
    out = tmp_path / "sim"
    with pytest.raises(launcher.DeckError, match="could not start"):
        launcher.run_deck("lammps", "collision", out, {}, launcher=str(fake), deck=probe_deck(tmp_path), quiet=True)
    assert not out.exists() and not list(tmp_path.glob("sim.tmp-*"))
    assert json.loads((tmp_path / "sim.failed" / "meta.json").read_text())["ok"] is False


@pytest.mark.parametrize("np_value", ["0", "-2"])
def test_rank_count_below_one_is_refused(capsys, previous_run, np_value):
    """Reason: --np 0 reached mpiexec."""
    out, before = previous_run
    rc, err = run_py(capsys, "--engine", "lammps", "--scene", "shear", "--out", out, f"--np={np_value}")
    assert rc == 1 and "--np" in err
    assert tree(out) == before


# ===================================================== class 6: resources
def test_rank_count_is_the_jobs_threads_not_the_configured_tasks():
    """Reason: `snakemake --cores 1` still started 2 ranks (tasks: 2 ignored the core limit); the command
    takes the job's threads, which snakemake caps at --cores."""
    C = configcheck.resolve(CONFIG, "paper")
    C["resources"]["lammps"]["tasks"] = 2  # as a cluster overlay sets it
    params = NS(
        engine="lammps",
        scene="shear",
        launcher=workflow_lib.launcher(C, "lammps"),
        deck_vars=workflow_lib.var_args(C, "lammps", "shear", 1),
    )
    cmd = workflow_lib.simulate_command(NS(launcher="run.py"), NS(sim="out"), params, 1)
    assert cmd[cmd.index("--np") + 1] == "1"


@pytest.mark.workflow
def test_cores_one_caps_the_simulation_threads(tmp_path):
    """Reason: snakemake's own plan for the paper preset with tasks: 2: 2 threads with --cores 2, 1 with --cores 1."""
    extra = tmp_path / "ranks.yaml"
    extra.write_text(yaml.safe_dump({"presets": {"paper": {"resources": {"lammps": {"tasks": 2}}}}}))
    target = "results/sim/lammps/hopper30/seed1"
    overlay = ["--configfile", ROOT / "config.yaml", extra]
    rc2, out2 = snakemake(["-n", "--cores", "2", "--config", "preset=paper", *overlay, "--", target], tmp_path / "wd")
    rc1, out1 = snakemake(["-n", "--cores", "1", "--config", "preset=paper", *overlay, "--", target], tmp_path / "wd")
    assert rc2 == 0 and rc1 == 0, out1[-2000:] + out2[-2000:]
    assert "threads: 2" in out2 and "threads: 2" not in out1


@pytest.mark.workflow
@pytest.mark.engine
def test_cores_one_runs_one_rank(tmp_path):
    """Reason: the real run: tasks: 2 under `--cores 1` starts one MPI rank (meta.json ntasks; with
    `mpi: auto` a single rank runs the engine without a launcher, else with -n 1)."""
    extra = tmp_path / "ranks.yaml"
    extra.write_text(yaml.safe_dump({"presets": {"tiny": {"resources": {"lammps": {"tasks": 2}}}}}))
    target = "results/tiny/sim/lammps/shear/seed1"
    rc, out = snakemake(
        ["--cores", "1", "--config", "preset=tiny", "--configfile", ROOT / "config.yaml", extra, "--", target],
        tmp_path / "wd",
        timeout=600,
    )
    assert rc == 0, out[-4000:]
    meta = json.loads((tmp_path / "wd" / target / "meta.json").read_text())
    cmd = meta["command"]
    assert meta["ntasks"] == 1 and ("-n" not in cmd or cmd[cmd.index("-n") + 1] == "1"), cmd
    assert Path(cmd[0]).name == "lmp" or "-n" in cmd, cmd


def test_ifc_failure_while_writing_keeps_the_previous_set(tmp_path, capsys, monkeypatch):
    """Reason: the IFC command wrote its four files one by one into --out (an old summary.json beside a new
    distributions.csv after a failure); it now builds the set aside and swaps it in whole."""
    from ifc import figures

    out = tmp_path / "ifc"
    assert ifc(capsys, "--step", "10", "--out", out, "--sampling", "nodes")[0] == 0
    before = tree(out)
    assert sorted(before) == ["distributions.csv", "fig2.png", "fig3.png", "summary.json"]

    def broken(*args, **kw):
        raise RuntimeError("figure failed")

    monkeypatch.setattr(figures, "figure3", broken)
    with pytest.raises(RuntimeError):
        ifc(capsys, "--step", "5", "--out", out, "--sampling", "nodes")
    assert tree(out) == before and not [p for p in tmp_path.iterdir() if atomic.is_scratch(p.name)]
