"""One error hierarchy: every exception class the master and the studies define derives from
master.errors.MasterError (the input errors from ProblemsError), so that a caller can catch
them all in one clause; only the interruption by a signal is a KeyboardInterrupt."""

import importlib
import inspect
import pkgutil

import pytest

from master import errors
from master.scenario import ScenarioError

#: not errors of the master's interface: a signal's interruption (a KeyboardInterrupt, so that
#: code that catches Exception does not swallow it), the isolation's internal wake-up, the
#: domain study's internal arithmetic signal
OUTSIDE = {"master.errors.Interrupted", "master.errors.StopRequested",
           "gptc_studies.domain.continuous._Outside"}


def _exception_classes():
    for package in ("master", "gptc_studies"):
        root = importlib.import_module(package)
        for info in pkgutil.walk_packages(root.__path__, package + "."):
            if info.name.endswith("__main__"):
                continue
            module = importlib.import_module(info.name)
            for _, cls in inspect.getmembers(module, inspect.isclass):
                if issubclass(cls, BaseException) and cls.__module__ == info.name:
                    yield f"{cls.__module__}.{cls.__qualname__}", cls


def test_every_error_of_the_master_and_the_studies_is_a_master_error():
    found = dict(_exception_classes())
    assert len(found) >= 10, sorted(found)
    wrong = [name for name, cls in found.items()
             if name not in OUTSIDE and not issubclass(cls, errors.MasterError)]
    assert wrong == []


@pytest.mark.parametrize("name", ["master.scenario.ScenarioError", "master.errors.UsageError",
                                  "gptc_studies.sweep.spec.SweepError",
                                  "gptc_studies.guarantee.limits.LimitsError",
                                  "gptc_studies.tune.cases.CasesError",
                                  "gptc_studies.tune.space.SpaceError"])
def test_the_input_errors_are_problems_errors_with_their_lines(name):
    module, _, cls_name = name.rpartition(".")
    cls = getattr(importlib.import_module(module), cls_name)
    assert issubclass(cls, errors.ProblemsError)
    exc = cls(["a: bad value 1", "b: bad value 2"])
    assert exc.problems == ["a: bad value 1", "b: bad value 2"] and "b: bad value 2" in str(exc)


def test_a_scenario_error_keeps_each_problem_on_one_line():
    exc = ScenarioError(["first\n  continued", "second"])
    assert exc.problems == ["first | continued", "second"]
    assert isinstance(exc, errors.ProblemsError) and isinstance(exc, errors.MasterError)
