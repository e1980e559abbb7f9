"""The paper's studies and tools on top of the generic master (``master``) and the control laws
(``gptc``): the ``gptc`` command (cli.py), the FMU build, the comparison with the baselines, the
sensitivity, sweep, tuning, guarantee and domain studies, the measured tables of the
documentation pages (report.py, markers.py), the third-party hosts.  It imports ``master`` and ``gptc``; neither imports it."""
