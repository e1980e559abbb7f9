"""The Python half of the front library (fmu_front/): how it finds, describes and talks to a
pythonfmu slave.

The front library compiles this source into a private namespace of its own (never into
``sys.modules``, so FMUs of other builds in the same process cannot replace it) the first time
it runs Python, and calls the functions below with plain values.  Everything that can crash a
host (pointers, buffer sizes, the FMI state machine, value references) is checked in C before
Python is entered; what is left here can only raise, and the C side turns an exception into
fmi2Error with the message of :func:`exception_text`.

The slave protocol is pythonfmu 0.7's ``Fmi2Slave`` (FMI 2.0): ``setup_experiment``,
``enter_initialization_mode``, ``exit_initialization_mode``, ``do_step`` (False: the step
failed), ``terminate``, ``get_real``/``set_real`` (and Integer, Boolean, String) with lists of
value references, ``_get_fmu_state``/``_set_fmu_state``, the static ``_fmu_state_to_bytes``/
``_fmu_state_from_bytes`` and the log queue of ``(status, category, msg)`` messages; or
pythonfmu3 0.3's ``Fmi3Slave`` (FMI 3.0): the same but ``setup_experiment(start_time)``,
``do_step`` returning an ``Fmi3StepResult`` (read by :func:`step3`), ``get_float64``/
``set_float64`` (and Int32, Int64, UInt64, Boolean, String) taking and giving the values of
arrays in order, whose sizes :func:`sizes` computes from their dimensions.
"""

import importlib
import json
import math
import sys
import traceback

#: variable types, as the C side numbers them (FMI 3.0: Float64, Int32, Boolean, String, ...)
REAL, INTEGER, BOOLEAN, STRING, INT64, UINT64 = 0, 1, 2, 3, 4, 5
#: the class names of the variable types (pythonfmu's, pythonfmu3's: Enumeration is an Int64)
_KINDS = {"Real": REAL, "Integer": INTEGER, "Boolean": BOOLEAN, "String": STRING,
          "Float64": REAL, "Int32": INTEGER, "Int64": INT64, "Enumeration": INT64,
          "UInt64": UINT64}
#: the states in which fmi*Set<Type> may set a variable (bits of the C side's rules)
IN_INSTANTIATED, IN_INITIALIZATION, IN_STEPPING, IN_CONFIGURATION, IN_RECONFIGURATION = \
    1, 2, 4, 8, 16
#: longest message handed to the host's logger
MESSAGE_LIMIT = 4000


def open_slave(resources, module_name, class_name, instance_name, visible, fmi=2):
    """The slave instance of class ``class_name`` in module ``module_name`` (a script in the
    FMU's ``resources`` folder, which goes first on sys.path as pythonfmu puts it), created
    with pythonfmu's keyword arguments; ``fmi``: the FMI version (2: a pythonfmu Fmi2Slave, 3:
    a pythonfmu3 Fmi3Slave)."""
    if resources not in sys.path:
        sys.path.insert(0, resources)
    module = importlib.import_module(module_name)
    cls = getattr(module, class_name, None)
    if not isinstance(cls, type):
        raise LookupError(f"module {module_name!r} ({getattr(module, '__file__', '?')}) has no "
                          f"class {class_name!r}")
    base = _slave_class(fmi)
    if base is not None and not issubclass(cls, base):
        raise TypeError(f"{module_name}.{class_name} is not a "
                        f"{'pythonfmu Fmi2Slave' if fmi == 2 else 'pythonfmu3 Fmi3Slave'}")
    return cls(instance_name=instance_name, resources=resources, visible=bool(visible))


def _slave_class(fmi):
    module = sys.modules.get("pythonfmu.fmi2slave" if fmi == 2 else "pythonfmu3.fmi3slave")
    return getattr(module, "Fmi2Slave" if fmi == 2 else "Fmi3SlaveBase", None)


def _kind(var):
    for c in type(var).__mro__:
        if c.__name__ in _KINDS:
            return _KINDS[c.__name__]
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


def setting_rules3(causality, variability, initial, has_setter):
    """The states in which FMI 3.0 allows fmi3Set<Type> on a variable (sections 3.2 and 4.2's
    states): structural parameters in configuration mode only (tunable ones in
    reconfiguration mode too); others before initialisation with initial exact or approx and
    inputs, in initialisation mode with initial exact and inputs, in step mode inputs and
    tunable parameters; never a constant, nor one the slave cannot set."""
    if not has_setter or variability == "constant" or causality == "independent":
        return 0
    if causality == "structuralParameter":
        return IN_CONFIGURATION | (IN_RECONFIGURATION if variability == "tunable" else 0)
    return setting_rules(causality, variability, initial, has_setter)


def describe(slave):
    """((value reference, type, setting rules, name, is an output), ...) of the slave's
    variables (FMI 2.0 or 3.0: their classes say) and the names of its log categories, for the
    C side's checks and its cache of the outputs."""
    rows = []
    fmi3 = any(c.__name__ == "Fmi3SlaveBase" for c in type(slave).__mro__)
    for vr, var in slave.vars.items():
        causality = _label(var.causality, "local")
        variability = _label(var.variability, "continuous")
        initial = _label(var.initial, None)
        if initial is None and causality in ("parameter", "structuralParameter"):
            initial = "exact"
        rules = (setting_rules3 if fmi3 else setting_rules)(causality, variability, initial,
                                                           var.setter is not None)
        rows.append((int(vr), _kind(var), rules, str(var.name), causality == "output"))
    return tuple(rows), tuple(str(c) for c in getattr(slave, "log_categories", {}))


def sizes(slave):
    """((value reference, number of values), ...) of the slave's arrays (FMI 3.0: variables
    with dimensions, each a fixed ``start`` or the value of a structural parameter)."""
    out = []
    for vr, var in slave.vars.items():
        dimensions = getattr(var, "dimensions", None) or []
        if dimensions:
            size = 1
            for d in dimensions:
                size *= int(d.start) if d.start else int(_value(slave.vars[int(d.value_reference)]))
            out.append((int(vr), size))
    return tuple(out)


def _value(var):
    value = var.getter()
    return getattr(value, "value", value)  # (pythonfmu3's UInt64 getters may give c_uint64)


def step3(current_time, step_size, slave):
    """fmi3DoStep's call of the slave: (status, eventHandlingNeeded, terminateSimulation,
    earlyReturn) of its ``Fmi3StepResult`` (None or True: a step done; False: Discard)."""
    result = slave.do_step(current_time, step_size)
    if result is None or isinstance(result, bool):  # (a bool as pythonfmu's: False failed)
        return (2 if result is False else 0), 0, 0, 0
    status = int(getattr(result, "status", 0))
    return (min(max(status, 0), 4), int(bool(result.eventHandlingNeeded)),
            int(bool(result.terminateSimulation)), int(bool(result.earlyReturn)))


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
    values of their types (finite Reals; an FMI 3.0 array's a list of such values), plus
    entries of names that are no variable's (pythonfmu restores those as attributes; the slave
    checks their content)."""
    if not isinstance(state, dict):
        raise ValueError(f"an FMU state is a dict of variable values, got {type(state).__name__}")
    kinds = {var.name: (_kind(var), bool(getattr(var, "dimensions", None)))
             for var in slave.vars.values()}
    for name, value in state.items():
        kind, array = kinds.get(name, (None, False))
        if kind is None:
            continue
        if array and not isinstance(value, list):
            raise ValueError(f"FMU state: variable {name} = {json.dumps(value)[:80]} is not a "
                             f"list (an array)")
        for item in value if array else [value]:
            _check_value(name, kind, item)


def _check_value(name, kind, value):
    if kind == REAL:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool) \
            and math.isfinite(value)
    elif kind in (INTEGER, INT64, UINT64):
        low, high = {INTEGER: (-2**31, 2**31), INT64: (-2**63, 2**63), UINT64: (0, 2**64)}[kind]
        ok = isinstance(value, int) and not isinstance(value, bool) and low <= value < high
    elif kind == BOOLEAN:
        ok = isinstance(value, bool)
    else:
        ok = isinstance(value, str)
    if not ok:
        type_name = ("Real", "Integer", "Boolean", "String", "Int64", "UInt64")[kind]
        raise ValueError(f"FMU state: variable {name} = {json.dumps(value)[:80]} is not a "
                         f"valid {type_name}")
