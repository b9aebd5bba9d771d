"""The decks and their Python helpers: :mod:`inputs.run` (the launcher), :mod:`inputs.deckvars`
(what each deck declares), :mod:`inputs.physics` (the contact physics of ``common/physics.in``)
and :mod:`inputs.make_geometry` (the LIGGGHTS geometry generator).  Standard library only."""
