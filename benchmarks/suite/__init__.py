"""The benchmark behind ``benchmarks/run_benchmarks.py`` (what it measures: ``benchmarks/README.md``).

One module per section: :mod:`.work_precision` (a), :mod:`.kernel_speed` (b), :mod:`.ensemble_speed` (c),
:mod:`.slider` (d), :mod:`.batch` (e), :mod:`.book_build` (f); :mod:`.kernel` is the kernel runner (b) and (e)
share, :mod:`.report` the report's header, summary, splice and files, :mod:`.config` the work of a full and of
a quick run, and :mod:`.common` what the tests import: the instruction-set constants, the C sources' paths and
the report helpers (standard library only).  Each section is ``section(cfg) -> (markdown, numbers)``.
"""
