"""The Python half of the front library (fmu_front/): how it finds, describes and talks to a
pythonfmu slave.

The front library compiles this source into a private namespace of its own (never into
``sys.modules``, so FMUs of other builds in the same process cannot replace it) the first time
it runs Python, and calls the functions below with plain values.  Everything that can crash a
host (pointers, buffer sizes, the FMI state machine, value references) is checked in C before
Python is entered; what is left here can only raise, and the C side turns an exception into
fmi2Error with the message of :func:`exception_text`.

The slave protocol is pythonfmu 0.7's ``Fmi2Slave``: ``setup_experiment``,
``enter_initialization_mode``, ``exit_initialization_mode``, ``do_step`` (False: the step
failed), ``terminate``, ``get_real``/``set_real`` (and Integer, Boolean, String) with lists of
value references, ``_get_fmu_state``/``_set_fmu_state``, the static ``_fmu_state_to_bytes``/
``_fmu_state_from_bytes`` and the log queue of ``(status, category, msg)`` messages.
"""

import importlib
import json
import math
import sys
import traceback

#: variable types, as the C side numbers them
REAL, INTEGER, BOOLEAN, STRING = 0, 1, 2, 3
#: the states in which fmi2Set<Type> may set a variable (bits of the C side's rules)
IN_INSTANTIATED, IN_INITIALIZATION, IN_STEPPING = 1, 2, 4
#: longest message handed to the host's logger
MESSAGE_LIMIT = 4000


def open_slave(resources, module_name, class_name, instance_name, visible):
    """The slave instance of class ``class_name`` in module ``module_name`` (a script in the
    FMU's ``resources`` folder, which goes first on sys.path as pythonfmu puts it), created
    with pythonfmu's keyword arguments."""
    if resources not in sys.path:
        sys.path.insert(0, resources)
    module = importlib.import_module(module_name)
    cls = getattr(module, class_name, None)
    if not isinstance(cls, type):
        raise LookupError(f"module {module_name!r} ({getattr(module, '__file__', '?')}) has no "
                          f"class {class_name!r}")
    base = _fmi2slave()
    if base is not None and not issubclass(cls, base):
        raise TypeError(f"{module_name}.{class_name} is not a pythonfmu Fmi2Slave")
    return cls(instance_name=instance_name, resources=resources, visible=bool(visible))


def _fmi2slave():
    module = sys.modules.get("pythonfmu.fmi2slave")
    return getattr(module, "Fmi2Slave", None)


def _kind(var):
    for kind, name in ((REAL, "Real"), (INTEGER, "Integer"), (BOOLEAN, "Boolean"),
                       (STRING, "String")):
        if any(c.__name__ == name for c in type(var).__mro__):
            return kind
    raise TypeError(f"variable {var.name!r} has an unknown type {type(var).__name__}")


def _label(value, default):
    """An enumeration member's name (pythonfmu's Fmi2Causality, ...), or the FMI default."""
    return default if value is None else getattr(value, "name", str(value))


def setting_rules(causality, variability, initial, has_setter):
    """The states in which FMI 2.0 allows fmi2Set<Type> on a variable (co-simulation,
    section 4.2.4's table): before initialisation variables with initial exact or approx and
    inputs, in initialisation mode those with initial exact and inputs, while stepping inputs
    and tunable parameters; never a constant, nor one the slave cannot set.  The arguments
    are the names of the attributes ("parameter", "fixed", "exact", ...), None where absent."""
    if not has_setter or variability == "constant":
        return 0
    rules = 0
    if initial in ("exact", "approx") or causality == "input":
        rules |= IN_INSTANTIATED
    if initial == "exact" or causality == "input":
        rules |= IN_INITIALIZATION
    if causality == "input" or (causality == "parameter" and variability == "tunable"):
        rules |= IN_STEPPING
    return rules


def describe(slave):
    """((value reference, type, setting rules, name, is an output), ...) of the slave's
    variables and the names of its log categories, for the C side's checks and its cache of
    the outputs."""
    rows = []
    for vr, var in slave.vars.items():
        causality = _label(var.causality, "local")
        variability = _label(var.variability, "continuous")
        initial = _label(var.initial, None)
        if initial is None and causality == "parameter":
            initial = "exact"
        rows.append((int(vr), _kind(var),
                     setting_rules(causality, variability, initial, var.setter is not None),
                     str(var.name), causality == "output"))
    return tuple(rows), tuple(str(c) for c in getattr(slave, "log_categories", {}))


def drain(queue):
    """The messages in the slave's log queue as ((status, category, text), ...), emptied."""
    out = []
    for msg in queue:
        status = int(getattr(msg, "status", 3))
        category = getattr(msg, "category", None)
        out.append((min(max(status, 0), 4), "" if category is None else str(category),
                    _clip(str(getattr(msg, "msg", msg)))))
    del queue[:]
    return tuple(out)


def exception_text(etype, value, tb):
    """One line for an exception that left the slave: its type, message and the innermost
    frame of the slave's code."""
    text = "".join(traceback.format_exception_only(etype, value)).strip().replace("\n", " | ")
    frames = traceback.extract_tb(tb) if tb is not None else []
    if frames:
        last = frames[-1]
        text += f" (in {last.name}, {last.filename}:{last.lineno})"
    return _clip(text)


def _clip(text):
    return text if len(text) <= MESSAGE_LIMIT else text[:MESSAGE_LIMIT - 3] + "..."


def state_to_bytes(slave, state):
    """The serialised form of an FMU state the slave returned (``_fmu_state_to_bytes``)."""
    data = type(slave)._fmu_state_to_bytes(state)
    if not isinstance(data, bytes):
        raise TypeError(f"_fmu_state_to_bytes returned {type(data).__name__}, not bytes")
    return data


def state_from_bytes(slave, data):
    """The FMU state serialised as ``data`` (``_fmu_state_from_bytes``), checked against the
    slave's variables by :func:`check_state`."""
    state = type(slave)._fmu_state_from_bytes(bytes(data))
    check_state(slave, state)
    return state


def check_state(slave, state):
    """Raise ValueError unless ``state`` is a dict whose entries are the slave's variables with
    values of their types (finite Reals), plus entries of names that are no variable's
    (pythonfmu restores those as attributes; the slave checks their content)."""
    if not isinstance(state, dict):
        raise ValueError(f"an FMU state is a dict of variable values, got {type(state).__name__}")
    kinds = {var.name: _kind(var) for var in slave.vars.values()}
    for name, value in state.items():
        kind = kinds.get(name)
        if kind is None:
            continue
        if kind == REAL:
            ok = isinstance(value, (int, float)) and not isinstance(value, bool) \
                and math.isfinite(value)
        elif kind == INTEGER:
            ok = isinstance(value, int) and not isinstance(value, bool) \
                and -2**31 <= value < 2**31
        elif kind == BOOLEAN:
            ok = isinstance(value, bool)
        else:
            ok = isinstance(value, str)
        if not ok:
            raise ValueError(f"FMU state: variable {name} = {json.dumps(value)[:80]} is not a "
                             f"valid {('Real', 'Integer', 'Boolean', 'String')[kind]}")
