"""Every test has a timeout (pytest-timeout, configured in pyproject.toml): 300 s, by the
"thread" method, which also ends a hang inside C code and works under pytest-xdist (the worker
ends, xdist reports the test as failed and starts another)."""

import tomllib
from pathlib import Path

PYPROJECT = Path(__file__).resolve().parents[1] / "pyproject.toml"


def test_every_test_has_a_timeout_that_works_under_xdist(pytestconfig):
    project = tomllib.loads(PYPROJECT.read_text())
    options = project["tool"]["pytest"]["ini_options"]
    assert (options["timeout"], options["timeout_method"]) == (300, "thread")
    assert any(r.startswith("pytest-timeout") for r in project["project"][
        "optional-dependencies"]["test"])
    assert pytestconfig.pluginmanager.hasplugin("timeout")
