"""Shared by tests/test_steady_lammps.py and test_steady_liggghts.py."""

from __future__ import annotations

from pathlib import Path


def check_postproc_finds_the_decks_verdict(out: Path, deck: dict) -> None:
    """postproc.steady, applied again to the run's series files, agrees with the deck's ``steady_state``
    record: the same blocks from the same start; where the deck's test passed, the first level window ends at
    the deck's step; where it found none within the transient, there is none before the transient's end."""
    from postproc import steady

    rec = steady.series_onset(out)
    assert rec["block_steps"] == deck["block_steps"] and rec["start_step"] == deck["step"] - deck["transient_steps"]
    if deck["reached"]:
        assert rec["onset_step"] == deck["step"]
    else:
        assert rec["onset_step"] is None or rec["onset_step"] > deck["step"]
