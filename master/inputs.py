"""Inputs a block uses that the scenario leaves without a value: one warning per input.

An FMU input (causality="input") the scenario neither connects nor gives a start value keeps the
FMU's own start value for the whole run, which is seldom what was meant (a forgotten
connection).  The master warns, before the run, about every such input the block uses.  Which
inputs a block uses is the FMU's to say; a block may declare it in its modelDescription.xml
(FMI 2.0: ``VendorAnnotations``, tool ``org.gptc.inputs``; FMI 3.0: ``<Annotations><Annotation
type="org.gptc.inputs">``; one ``<Inputs>`` element):

- ``<Input name="I" parameter="P" minimum="K"/>``: input I is used only when the Integer
  parameter P is >= K (a controller of chain order n reads x1..xn of its five inputs);
- ``<Input name="I" optional="true"/>``: I's start value is a default the block is meant to run
  with (a constant reference, no known dynamics); no warning.

An input the annotation does not name (every input of an FMU without it) is used and needs a
value.  An FMI 3.0 input array counts as connected when connections feed every element.  The
warnings are not errors: the run goes ahead.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Iterable, List, Optional, Tuple

from .timing_rules import vendor_elements

TOOL = "org.gptc.inputs"


@dataclass(frozen=True)
class InputRule:
    """How a block uses its input ``name`` (module docstring): only when the Integer
    ``parameter`` is >= ``minimum`` (parameter None: always); ``optional``: its start value is a
    default the block runs with."""

    name: str
    parameter: Optional[str] = None
    minimum: int = 0
    optional: bool = False


def read_rules(md_file) -> Dict[str, InputRule]:
    """The input rules of a modelDescription.xml (``md_file``, a binary file object) by input
    name, read up to ModelVariables only; raises ValueError for a malformed rule."""
    rules: Dict[str, InputRule] = {}
    for el in vendor_elements(md_file, TOOL, "Input"):
        name, parameter, minimum = el.get("name"), el.get("parameter"), el.get("minimum")
        optional = el.get("optional", "false")
        try:
            if not name or optional not in ("true", "false") or \
                    (parameter is None) != (minimum is None):
                raise ValueError
            rules[name] = InputRule(name, parameter, int(minimum or 0), optional == "true")
        except ValueError:
            raise ValueError(f"malformed {TOOL} rule {dict(el.attrib)!r}") from None
    return rules


def unset(components: Dict[str, object], connections: Iterable[Tuple[str, str, str, str]]
          ) -> List[str]:
    """One line per input a block uses (module docstring) that no connection feeds and the
    scenario gives no start value, naming the component and the input, in the components'
    order.

    components: the scenario's components (master.scenario.Component: their variables, the
    start values the scenario sets in ``parameters``, the ``input_rules``); connections: the
    (source component, variable, destination component, variable) connections."""
    fed = {(c2, v2) for _, _, c2, v2 in connections}
    lines = []
    for name, comp in components.items():
        rules = getattr(comp, "input_rules", {}) or {}
        for var in comp.variables.values():
            if var.causality != "input" or (name, var.name) in fed or \
                    var.name in comp.parameters:
                continue
            rule = rules.get(var.name)
            why = ""
            if rule is not None:
                if rule.optional:
                    continue
                if rule.parameter is not None:
                    value = comp.start(rule.parameter)
                    try:
                        if int(value) < rule.minimum:
                            continue
                    except (TypeError, ValueError):
                        pass  # (a parameter the FMU lacks is reported by the scenario check)
                    why = f" (used for {rule.parameter} = {value} >= {rule.minimum})"
            lines.append(f"component {name!r}: input {var.name} is not connected and the "
                         f"scenario sets no start value for it{why}: it keeps the FMU's start "
                         f"value {var.start} for the whole run")
    return lines
