"""Every test has a timeout (pytest-timeout, pyproject.toml): 300 s, by the "thread" method,
which also ends a hang inside C code and works under pytest-xdist (the worker ends, xdist
reports the test as failed and starts another)."""


def test_every_test_has_a_timeout_that_works_under_xdist(pytestconfig):
    assert pytestconfig.pluginmanager.hasplugin("timeout")
    assert float(pytestconfig.getini("timeout")) == 300.0
    assert pytestconfig.getini("timeout_method") == "thread"
