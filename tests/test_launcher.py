"""inputs/run.py: the contract between decks and the launcher, on both real engines (tiny decks, < 1 s each)."""

import json

import pytest
from engines import needs, uses

from inputs.run import DeckError, run_deck

ENGINES = ["lammps", "liggghts"]


def _deck(tmp_path, body):
    deck = tmp_path / "in.probe"
    deck.write_text("variable shift index 5.0\ninclude ${inputs_dir}/common/physics.in\n" + body)
    return deck


@uses("lammps")
def test_negative_value_reaches_the_lammps_deck(tmp_path):
    """Reason: every deck parameter travels as -var; LAMMPS takes negative numbers there as values."""
    deck = _deck(
        tmp_path,
        'variable twice equal 2*${shift}\nprint "DECK_META twice ${twice}"\n'
        'print "DECK_META tc ${tc}"\nprint DECK_DONE\n',
    )
    meta = run_deck("lammps", "collision", tmp_path / "out", {"shift": "-1.5"}, deck=deck, quiet=True)
    assert meta["deck_meta"]["twice"] == pytest.approx(-3.0)
    assert meta["deck_meta"]["tc"] == pytest.approx(2.2355262e-3, rel=1e-6)  # physics.in
    assert json.loads((tmp_path / "out" / "meta.json").read_text())["ok"] is True


def test_negative_value_is_refused_for_liggghts_before_running(tmp_path):
    """Reason: LIGGGHTS reads '-1.5' after -var as a new switch and aborts with an empty log; run.py
    must say so, naming the variable, before the engine starts."""
    with pytest.raises(DeckError, match="shift=-1.5"):
        run_deck("liggghts", "collision", tmp_path / "out", {"shift": "-1.5"}, deck=_deck(tmp_path, ""))
    assert not list(tmp_path.glob("out*"))


@pytest.mark.engine
@pytest.mark.parametrize("engine", [pytest.param(e, marks=needs(e)) for e in ENGINES])
def test_physics_include_gives_the_same_tc_in_both_engines(tmp_path, engine):
    """Reason: t_c is defined once (inputs/common/physics.in) and must evaluate identically in both engines."""
    deck = _deck(tmp_path, 'print "DECK_META tc ${tc}"\nprint "DECK_META dt ${dt}"\nprint DECK_DONE\n')
    meta = run_deck(engine, "collision", tmp_path / "out", {}, deck=deck, quiet=True)
    assert meta["deck_meta"]["tc"] == pytest.approx(2.2355262e-3, rel=1e-6)
    assert meta["deck_meta"]["dt"] == pytest.approx(0.01 * meta["deck_meta"]["tc"], rel=1e-12)


@pytest.mark.engine
@pytest.mark.parametrize("engine", [pytest.param(e, marks=needs(e)) for e in ENGINES])
@pytest.mark.parametrize(
    "body,reason",
    [
        ('print "DECK_FAILED: overlap 0.9 d_p > overlap_max"\nprint DECK_DONE\n', "overlap 0.9"),
        ('print "no completion marker"\n', "DECK_DONE"),
    ],
)
def test_failed_run_leaves_nothing_that_looks_complete(tmp_path, engine, body, reason):
    """Reason: a deck's failure marker, or a deck that stops early, must give an error and no output dir."""
    out = tmp_path / "out"
    with pytest.raises(DeckError, match=reason):
        run_deck(engine, "collision", out, {}, deck=_deck(tmp_path, body), quiet=True)
    assert not out.exists()
    failed = tmp_path / "out.failed"
    assert json.loads((failed / "meta.json").read_text())["ok"] is False


def test_bad_variable_name_is_refused_before_running(tmp_path):
    """Reason: a malformed -var name must fail before any engine starts."""
    with pytest.raises(DeckError, match="bad variable name"):
        run_deck("lammps", "collision", tmp_path / "out", {"1psi": "3"}, deck=_deck(tmp_path, ""))
    assert not (tmp_path / "out").exists() and not list(tmp_path.glob("out.tmp-*"))


@uses("lammps")
def test_python_view_of_physics_in_matches_the_engines(tmp_path):
    """Reason: inputs/physics.py reads physics.in's defaults; its t_c must equal the one LAMMPS evaluates."""
    from inputs.physics import contact_physics

    deck = _deck(tmp_path, 'print "DECK_META tc ${tc}"\nprint "DECK_META rho ${rho}"\nprint DECK_DONE\n')
    meta = run_deck("lammps", "collision", tmp_path / "out", {"dt_frac": "0.02"}, deck=deck, quiet=True)
    phys = contact_physics(dt_frac=0.02)
    assert phys.tc == pytest.approx(meta["deck_meta"]["tc"], rel=1e-12)
    assert phys.rho == pytest.approx(meta["deck_meta"]["rho"], rel=1e-12)
    assert phys.shear_rate(8.23e-6) == pytest.approx(5.955e-3, rel=1e-3)


def test_liggghts_ranks_are_not_bound_to_core_0():
    """Reason: OpenMPI's mpirun binds a job's ranks to cores counted from core 0 (its documented
    default for np <= 2), so two LIGGGHTS jobs side by side shared core 0 and ran at half speed;
    the default launcher says --bind-to none, and one rank runs without a launcher at all."""
    import shutil

    from inputs.run import engine_command

    if shutil.which("liggghts") is None:
        pytest.skip("LIGGGHTS not installed")
    two = engine_command("liggghts", 2, None)
    assert two[:1] == ["/usr/bin/mpirun"] and two[two.index("--bind-to") + 1] == "none", two
    assert engine_command("liggghts", 1, None) == [shutil.which("liggghts")]
