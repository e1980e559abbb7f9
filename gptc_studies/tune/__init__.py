"""The tuning aid (beyond the paper): controller and observer parameters that keep the envelope
and respect actuator limits, worst case over an initial-error sample and the stated mismatch.

Modules: :mod:`.space` (search space), :mod:`.cases` (initial-error sample, mismatch),
:mod:`.worker` (one run in a Dask worker), :mod:`.objective` (worst case, objectives,
constraints, Pareto front), :mod:`.driver` (optuna on the cluster of gptc_studies.sweep),
:mod:`.output` (table, Pareto plot, tuned scenario, diagnosis), :mod:`.cli`
(``gptc tune``).
"""
