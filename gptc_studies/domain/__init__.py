"""The domain of the "global" claim (Remarks 5-6: errors arising later inside the envelope
reconverge within T), measured: which late perturbations of which size reconverge, as a
function of the step h, the regularisation width eps and the kick timing, with the
continuous-time loop as the limit h -> 0.  Run by ``gptc global --domain``.

Modules: grid (plants, perturbation kinds and sizes, h, eps, timings, the scenario of one
setting), discrete (one perturbation of the sampled loop on the monolithic reference, from a
saved state), continuous (the continuous-time reference: scipy's adaptive solver, ideal
observer), study (the two phases of runs on the Dask cluster of gptc_studies.sweep), report
(boundaries in docs/global_domain.json, the Markdown table, the heat map, the (h, eps)
trade-off).
"""
