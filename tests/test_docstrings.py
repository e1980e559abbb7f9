"""Every public function, class and method of gptc, gptc_fmi and master has a docstring that
names each of its parameters (python-control's docstrings_test.py habit).

What is checked: every module of the three packages (pkgutil.walk_packages; the generated
modules, whose names contain "generated", are skipped), and in each module every public name
(not starting with "_") bound to a function or class defined there (``__module__`` is the
module), and every public function, classmethod and staticmethod defined in such a class's body
(properties take no parameters and are not checked).

The rules:

- a function or method has a docstring (``inspect.getdoc``, so an override without one of its
  own takes the docstring of the method it overrides); a class has one of its own (getdoc would
  hand an undocumented subclass its base's, e.g. Exception's; the signature dataclasses and
  namedtuples write into an undocumented class does not count);
- each parameter is named in the docstring as a whole word (``\\bname\\b``), except the first
  parameter (self, cls) of a method that is not a staticmethod, and private parameters (a
  leading underscore, e.g. a dataclass's internal cache field);
- the parameters of a class's own ``__init__`` / ``__new__`` are named in the class docstring or
  in that method's docstring; when the method is the one dataclasses / namedtuple generate (its
  parameters are the fields), a field may instead carry a comment on the line that declares it
  (``x: float = 0.0  # the state, rad``, or a ``#:`` comment on the line above), where this
  project documents fields;
- a ``*args`` / ``**kwargs`` parameter is exempt when it is only passed through: every use of it
  in the function's body is ``*args`` / ``**kwargs`` in a call, so its meaning is the callee's;
  one the body reads (iterates, indexes, serialises, ...) is documented like any other;
- the methods in :data:`EXEMPT` implement an external interface that documents their
  parameters: they need no parameter in their docstring, but a docstring of their own (one line
  naming the call they implement).  An entry that no longer applies (no such method, or its
  docstring now names every parameter) fails :func:`test_exemptions_are_needed`, so the list
  stays short.

The FMU scripts (plant_fmu/, controller_fmu/, observer_fmu/) are not modules of these packages
and are not checked; their Fmi2Slave overrides would fall under the same exemption.
"""

import ast
import dataclasses
import importlib
import inspect
import io
import pkgutil
import re
import sys
import textwrap
import tokenize
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

PACKAGES = ("gptc", "gptc_fmi", "master", "gptc_studies", "native_fmu")

#: modules that may be skipped because they cannot be imported here, each with the reason
#: (none at present: every module imports in the project's environment)
UNIMPORTABLE = {}

#: methods exempt from the parameter rule (each still needs a one-line docstring of its own)
EXEMPT = {
    # pythonfmu's Fmi2Slave overrides: the FMI 2.0 co-simulation calls as pythonfmu declares
    # them (start_time/stop_time/tolerance of fmi2SetupExperiment, current_time/step_size of
    # fmi2DoStep, value references vrs and values of fmi2Get*/fmi2Set*); the FMI 2.0 standard
    # and pythonfmu document the parameters, the docstrings name the call
    "gptc_fmi.slave.GptcSlave": {
        "setup_experiment", "do_step", "get_real", "set_real"},
    # (the FMI-call methods of master.instance.LocalInstance, master.isolate.proxy.ProxyInstance
    # and the do_* request handlers of master.isolate.worker.Worker mirror fmpy's FMU2Slave,
    # but their one-line docstrings name their few parameters: they need no entry)
}

_PRAGMA = re.compile(r"^(noqa|type:|pragma|fmt:)")


# -- collecting ------------------------------------------------------------------------------
def _modules():
    """(imported modules, {module name: why it did not import})."""
    found, failed = [], {}

    def onerror(name):
        failed[name] = f"{sys.exc_info()[0].__name__}: {sys.exc_info()[1]}"

    for package in PACKAGES:
        root = importlib.import_module(package)
        found.append(root)
        for info in pkgutil.walk_packages(root.__path__, package + ".", onerror=onerror):
            if "generated" in info.name or info.name in UNIMPORTABLE or \
                    info.name.endswith(".__main__"):  # running the command is not importing
                continue
            try:
                found.append(importlib.import_module(info.name))
            except Exception as exc:
                failed[info.name] = f"{type(exc).__name__}: {exc}"
    return found, {k: v for k, v in failed.items() if k not in UNIMPORTABLE}


def _is_function(obj) -> bool:
    return callable(obj) and not inspect.isclass(obj) and inspect.isfunction(inspect.unwrap(obj))


def _members(module):
    """(qualified name, function or class, its class or None, whether its first parameter is
    self/cls) of the public objects the module defines."""
    for name, obj in vars(module).items():
        if name.startswith("_") or getattr(obj, "__module__", None) != module.__name__:
            continue
        if inspect.isclass(obj):
            yield f"{module.__name__}.{obj.__qualname__}", obj, None, False
            for key, value in vars(obj).items():
                if key.startswith("_"):
                    continue
                bound = not isinstance(value, staticmethod)
                if isinstance(value, (classmethod, staticmethod)):
                    value = value.__func__
                if _is_function(value) and value.__module__ == module.__name__:
                    yield f"{module.__name__}.{obj.__qualname__}.{key}", value, obj, bound
        elif _is_function(obj):
            yield f"{module.__name__}.{getattr(obj, '__qualname__', name)}", obj, None, False


# -- the rules -------------------------------------------------------------------------------
def _class_doc(cls):
    """The class's own docstring, None when it has none (or only the generated signature)."""
    doc = cls.__doc__
    if not doc or not doc.strip():
        return None
    if ((dataclasses.is_dataclass(cls) or hasattr(cls, "_fields"))
            and doc.startswith(cls.__name__ + "(")):
        return None
    return inspect.cleandoc(doc)


def _passed_through(func, name: str) -> bool:
    """True when every use of the parameter ``name`` in ``func``'s body is ``*name`` or
    ``**name`` in a call."""
    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(inspect.unwrap(func))))
    except (OSError, TypeError, SyntaxError):
        return False
    node = next(n for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef,
                                                             ast.AsyncFunctionDef)))
    spread = set()
    for call in ast.walk(node):
        if isinstance(call, ast.Call):
            spread.update(id(a.value) for a in call.args if isinstance(a, ast.Starred))
            spread.update(id(k.value) for k in call.keywords if k.arg is None)
    uses = [n for n in ast.walk(node) if isinstance(n, ast.Name) and n.id == name]
    return bool(uses) and all(id(n) in spread for n in uses)


def _commented_fields(cls):
    """Names of the fields declared in the class body with a comment on their line(s) (or a
    ``#:`` comment on the line above)."""
    try:
        source = textwrap.dedent("".join(inspect.getsourcelines(cls)[0]))
        tree = ast.parse(source)
        comments = {tok.start[0]: tok.string for tok in
                    tokenize.generate_tokens(io.StringIO(source).readline)
                    if tok.type == tokenize.COMMENT}
    except (OSError, TypeError, SyntaxError, tokenize.TokenError):
        return set()
    body = next(n for n in tree.body if isinstance(n, ast.ClassDef)).body
    documented = set()
    for stmt in body:
        if isinstance(stmt, ast.AnnAssign) and isinstance(stmt.target, ast.Name):
            said = [comments[r][1:].strip() for r in range(stmt.lineno, stmt.end_lineno + 1)
                    if r in comments]
            above = comments.get(stmt.lineno - 1, "")
            if any(s and not _PRAGMA.match(s) for s in said) or above.startswith("#:"):
                documented.add(stmt.target.id)
    return documented


def _parameters(func, skip_first: bool):
    """The parameters of ``func`` the rules ask to be documented."""
    try:
        params = list(inspect.signature(func).parameters.values())
    except (TypeError, ValueError):
        return []
    if skip_first and params:
        params = params[1:]
    return [p for p in params if not p.name.startswith("_")
            and (p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)
                 or not _passed_through(func, p.name))]


def _named(name: str, text: str) -> bool:
    return re.search(rf"\b{re.escape(name)}\b", text) is not None


def _constructors(cls, module):
    """(function, written in the module's source) of the class's own __init__ / __new__."""
    for key in ("__init__", "__new__"):
        func = vars(cls).get(key)
        if isinstance(func, staticmethod):
            func = func.__func__
        if not inspect.isfunction(func):
            continue
        written = func.__code__.co_filename == getattr(module, "__file__", None)
        generated = func.__code__.co_filename == "<string>" and (
            dataclasses.is_dataclass(cls) or hasattr(cls, "_fields"))
        if written or generated:
            yield func, written


def offenders(modules):
    """Every breach of the rules in ``modules``, one line each: ``module.qualname: what``."""
    found = []
    for module in modules:
        for qualname, obj, owner, bound in _members(module):
            if inspect.isclass(obj):
                doc = _class_doc(obj)
                if doc is None:
                    found.append(f"{qualname}: missing docstring")
                    continue
                for func, written in _constructors(obj, module):
                    own = func.__doc__ if written else None
                    text = doc + "\n" + (inspect.cleandoc(own) if own else "")
                    fields = set() if written else _commented_fields(obj)
                    for p in _parameters(func, skip_first=True):
                        if not _named(p.name, text) and p.name not in fields:
                            where = "class or __init__ docstring" if written else \
                                "class docstring or a comment on the field"
                            found.append(f"{qualname}: parameter {p.name!r} not documented "
                                         f"({where})")
                continue
            exempt = owner is not None and obj.__name__ in EXEMPT.get(
                f"{module.__name__}.{owner.__qualname__}", ())
            own = inspect.unwrap(obj).__doc__
            if exempt:
                if not (own and own.strip()):
                    found.append(f"{qualname}: missing docstring (exempt from the parameter "
                                 f"rule, but needs one line naming the call it implements)")
                continue
            doc = inspect.getdoc(obj)
            if not doc:
                found.append(f"{qualname}: missing docstring")
                continue
            for p in _parameters(obj, skip_first=bound):
                if not _named(p.name, doc):
                    found.append(f"{qualname}: parameter {p.name!r} not documented")
    return found


# -- the tests -------------------------------------------------------------------------------
def test_every_module_imports():
    modules, failed = _modules()
    assert len(modules) > 50, [m.__name__ for m in modules]
    assert not failed, "modules that do not import (add them to UNIMPORTABLE only with a " \
        "reason):\n" + "\n".join(f"{k}: {v}" for k, v in failed.items())


def test_public_callables_document_their_parameters():
    found = offenders(_modules()[0])
    assert not found, f"{len(found)} docstring problems:\n" + "\n".join(found)


def test_exemptions_are_needed():
    """Each EXEMPT entry names an existing method whose docstring leaves a parameter out."""
    stale = []
    for owner, methods in EXEMPT.items():
        module_name, _, class_name = owner.rpartition(".")
        cls = getattr(importlib.import_module(module_name), class_name, None)
        for method in sorted(methods):
            func = vars(cls).get(method) if cls is not None else None
            if not inspect.isfunction(func):
                stale.append(f"{owner}.{method}: no such method")
                continue
            doc = inspect.getdoc(func) or ""
            if all(_named(p.name, doc) for p in _parameters(func, skip_first=True)):
                stale.append(f"{owner}.{method}: documents its parameters, remove the exemption")
    assert not stale, "\n".join(stale)


_EXAMPLE = '''
"""An example module."""
from dataclasses import dataclass


def nodoc(a):
    return a


def half(a, b, *rest, **options):
    """Uses a only."""
    print(*rest)
    return options


class Thing:
    """A thing."""

    def __init__(self, size, colour):
        """colour: its colour."""

    def grow(self, by):
        """Grows."""

    @staticmethod
    def make(self):
        """Makes one."""


@dataclass
class Field:
    """A field."""

    width: float  # m
    depth: float


@dataclass
class Bare:
    n: int = 0
'''


def test_the_rules_catch_what_they_should(tmp_path, monkeypatch):
    """The checker reports each kind of breach (so the main test can fail)."""
    (tmp_path / "docstrings_example.py").write_text(_EXAMPLE)
    monkeypatch.syspath_prepend(str(tmp_path))
    sys.modules.pop("docstrings_example", None)
    module = importlib.import_module("docstrings_example")
    try:
        assert offenders([module]) == [
            "docstrings_example.nodoc: missing docstring",
            "docstrings_example.half: parameter 'b' not documented",
            "docstrings_example.half: parameter 'options' not documented",
            "docstrings_example.Thing: parameter 'size' not documented (class or __init__ "
            "docstring)",
            "docstrings_example.Thing.grow: parameter 'by' not documented",
            "docstrings_example.Thing.make: parameter 'self' not documented",
            "docstrings_example.Field: parameter 'depth' not documented (class docstring or a "
            "comment on the field)",
            "docstrings_example.Bare: missing docstring",
        ]
    finally:
        sys.modules.pop("docstrings_example", None)
