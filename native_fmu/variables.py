"""The variables header of a native FMU and its modelDescription.xml, from the model
description of the Python FMU of the same block.

:func:`header` gives the C header the block's glue and ``runtime.c`` include: MODEL_IDENTIFIER,
MODEL_GUID (checked by fmi2Instantiate), ``#define VR_<name> <value reference>`` for every
variable, N_VR, N_INTEGER and ``INT_<name>`` (the Integers' slots in State.integer), and
VARIABLES_INIT, the table of names, types, slots, causalities, variabilities, initials and start
values from which the runtime sets defaults, decides what may be set when and names variables
in its messages (the entries of runtime.h).

:func:`model_description` gives the native FMU's modelDescription.xml: the Python FMU's text
with a new GUID (:func:`native_guid`), ``generationTool="gptc native"``, no
generationDateAndTime, and the ``<CoSimulation>`` element of what the runtime implements
(needsExecutionTool="false", canBeInstantiatedOnlyOncePerProcess="false", FMU states, the source
file); everything else (units, descriptions, vendor annotations, variables, model structure) is
kept byte for byte.
"""

from __future__ import annotations

import re
import uuid
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import List, Optional

#: the namespace of the native GUIDs (uuid5 of block name and source digest)
GUID_NAMESPACE = uuid.UUID("5b0f3c1e-9d2a-4f57-8a51-6c1d0e4b7a93")
GENERATION_TOOL = "gptc native"
C_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")

CAUSALITIES = ("parameter", "calculatedParameter", "input", "output", "local", "independent")
VARIABILITIES = ("constant", "fixed", "tunable", "discrete", "continuous")
INITIALS = ("none", "exact", "approx", "calculated")


class VariablesError(ValueError):
    """A model description the runtime cannot serve (a name that is no C identifier, a type
    other than Real and Integer, value references that are not 0..N-1, ...)."""


@dataclass(frozen=True)
class Variable:
    """A ScalarVariable of a model description, its FMI 2.0 defaults resolved."""

    name: str          # its name (a C identifier)
    vr: int            # its value reference
    type: str          # "Real" or "Integer"
    causality: str     # FMI 2.0's causality ("parameter", "input", "output", ...)
    variability: str   # FMI 2.0's variability ("fixed", "continuous", ...)
    initial: str       # "none" where the variable has no initial
    start: float       # its start value (0 where none is given)


def _default_initial(causality: str, variability: str) -> str:
    """FMI 2.0 section 2.2.7: the initial of a variable that does not state one."""
    if variability == "constant" or causality == "parameter":
        return "exact"
    if causality in ("input", "independent"):
        return "none"
    return "calculated"


def variables(md_text: str) -> List[Variable]:
    """The model variables of the modelDescription.xml text ``md_text``, ordered by value
    reference; raises
    VariablesError for what the runtime cannot serve."""
    root = ET.fromstring(md_text)
    found = []
    for sv in root.iter("ScalarVariable"):
        name = sv.get("name", "")
        if not C_IDENTIFIER.match(name):
            raise VariablesError(f"variable {name!r} is not a C identifier (VR_<name> is a macro)")
        typed = [t for t in sv if t.tag in ("Real", "Integer", "Boolean", "String",
                                            "Enumeration")]
        if len(typed) != 1 or typed[0].tag not in ("Real", "Integer"):
            raise VariablesError(f"variable {name}: the runtime has Real and Integer variables "
                                 f"only, not {[t.tag for t in typed]}")
        causality = sv.get("causality", "local")
        variability = sv.get("variability", "continuous")
        if causality not in CAUSALITIES or variability not in VARIABILITIES:
            raise VariablesError(f"variable {name}: unknown causality {causality!r} or "
                                 f"variability {variability!r}")
        initial = sv.get("initial") or _default_initial(causality, variability)
        if initial not in INITIALS:
            raise VariablesError(f"variable {name}: unknown initial {initial!r}")
        start = float(typed[0].get("start", "0"))
        if start != start or start in (float("inf"), float("-inf")):
            raise VariablesError(f"variable {name}: start value {start} is not finite")
        found.append(Variable(name, int(sv.get("valueReference", "-1")), typed[0].tag,
                              causality, variability, initial, start))
    found.sort(key=lambda v: v.vr)
    if [v.vr for v in found] != list(range(len(found))):
        raise VariablesError(f"value references must be 0..{len(found) - 1}, each once: "
                             f"{[v.vr for v in found]}")
    return found


def guid_of(md_text: str) -> str:
    """The guid attribute of the modelDescription.xml text ``md_text``."""
    return ET.fromstring(md_text).get("guid", "")


def model_identifier_of(md_text: str) -> str:
    """The co-simulation modelIdentifier of the modelDescription.xml text ``md_text``."""
    cs = ET.fromstring(md_text).find("CoSimulation")
    if cs is None or not cs.get("modelIdentifier"):
        raise VariablesError("the model description has no co-simulation modelIdentifier")
    return cs.get("modelIdentifier")


def _c_enum(prefix: str, value: str) -> str:
    return prefix + re.sub(r"(?<!^)([A-Z])", r"_\1", value).upper()


def header(md_text: str, guid: Optional[str] = None) -> str:
    """The C variables header of the model description ``md_text``; MODEL_GUID is ``guid``
    (default: the description's own)."""
    model_id = model_identifier_of(md_text)
    guid = guid_of(md_text) if guid is None else guid
    if not re.fullmatch(r"[\w{}-]{1,47}", guid):
        raise VariablesError(f"GUID {guid!r} does not fit the serialised state's 47 characters")
    vs = variables(md_text)
    integers = [v for v in vs if v.type == "Integer"]
    guard = f"GPTC_{model_id.upper()}_VARIABLES_H"
    lines = [f"/* {model_id}: the model variables, generated by native_fmu/variables.py from its",
             " * modelDescription.xml (see native_fmu/runtime.h) */", f"#ifndef {guard}",
             f"#define {guard}", "", f'#define MODEL_IDENTIFIER "{model_id}"',
             f'#define MODEL_GUID "{guid}"', "",
             *(f"#define VR_{v.name} {v.vr}" for v in vs), f"#define N_VR {len(vs)}", "",
             *(f"#define INT_{v.name} {i}" for i, v in enumerate(integers)),
             f"#define N_INTEGER {len(integers)}", "",
             "/* {name, type, slot, causality, variability, initial, start} */",
             "#define VARIABLES_INIT { \\"]
    for v in vs:
        slot = integers.index(v) if v.type == "Integer" else v.vr
        lines.append(f'    {{"{v.name}", {_c_enum("T_", v.type)}, {slot}, '
                     f'{_c_enum("C_", v.causality)}, {_c_enum("V_", v.variability)}, '
                     f'{_c_enum("I_", v.initial)}, {float(v.start)!r}}}, \\')
    lines += ["}", "", "#endif", ""]
    return "\n".join(lines)


def native_guid(block_name: str, digest: str) -> str:
    """The GUID of a native FMU: uuid5 of the block name ``block_name`` and the ``digest`` of
    its sources (a rebuild of the same sources keeps it), in braces."""
    return "{" + str(uuid.uuid5(GUID_NAMESPACE, f"{block_name}\n{digest}")) + "}"


def _co_simulation(model_id: str, source_file: str) -> str:
    return (f'<CoSimulation modelIdentifier="{model_id}" needsExecutionTool="false" '
            'canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" '
            'maxOutputDerivativeOrder="0" canRunAsynchronuously="false" '
            'canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" '
            'canGetAndSetFMUstate="true" canSerializeFMUstate="true" '
            'providesDirectionalDerivative="false">\n\t\t<SourceFiles>\n'
            f'\t\t\t<File name="{source_file}"/>\n\t\t</SourceFiles>\n\t</CoSimulation>')


def model_description(python_md: str, guid: str, source_file: str) -> str:
    """The native FMU's modelDescription.xml from the Python FMU's ``python_md``: the GUID
    ``guid``, generationTool "gptc native", no generationDateAndTime, the runtime's
    ``<CoSimulation>`` (compiled from ``source_file``); the rest of the text unchanged."""
    model_id = model_identifier_of(python_md)
    text, n = re.subn(r'\bguid="[^"]*"', f'guid="{guid}"', python_md, count=1)
    text, m = re.subn(r'\bgenerationTool="[^"]*"', f'generationTool="{GENERATION_TOOL}"', text,
                      count=1)
    text = re.sub(r'\s+generationDateAndTime="[^"]*"', "", text, count=1)
    text, k = re.subn(r"<CoSimulation\b[^>]*?(/>|>.*?</CoSimulation>)",
                      lambda _: _co_simulation(model_id, source_file), text, count=1, flags=re.S)
    if (n, m, k) != (1, 1, 1):
        raise VariablesError("the model description lacks a guid, a generationTool or a "
                             "<CoSimulation> element")
    ET.fromstring(text)  # still well-formed
    return text
