"""The core under both FMUs and the harness: standard library only.

:mod:`.spec` (typed parameters), :mod:`.dual` (forward-mode derivatives),
:mod:`.paths` (arc-length paths, bottom profiles, the frozen arc),
:mod:`.frame` (the Serret-Frenet frame: errors, rates, angles),
:mod:`.model` (the vehicle model terms), :mod:`.ports` (port tables) and
:mod:`.fmi` (the FMI slave glue, which also imports pythonfmu).  Every FMU
bundles this package under a name of its own (``harness.fmubuild``).
"""
