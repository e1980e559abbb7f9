"""The fmpy-based co-simulation master: scenario loading and validation, stepping, results,
plots, and the build of the project's FMUs."""
