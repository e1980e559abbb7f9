"""Timing parameters of sampled-data blocks, derived from the stepping and the connections.

A block declares them in its modelDescription.xml (FMI 2.0: ``VendorAnnotations``, tool
``org.gptc.timing``, see :data:`gptc_fmi.block.TIMING_TOOL`; FMI 3.0: the same elements in
``<Annotations><Annotation type="org.gptc.timing">``; an FMU without the annotation, a Modelica
plant say, has none).  A rule may name an FMI 3.0 array (``sample="x"``) or one of its
elements (``x[1]``): master.scenario passes each element connection under both names.

- ``<Delay kind="computation" parameter="P" sample="S" output="O"/>``: P is the number of
  communication steps between the sample the block reads on its input S and the step from
  which its output O acts on S's source (a controller: the plant);
- ``<Delay kind="input" parameter="P" input="I" sample="S"/>``: P is the number of steps
  between the value the block reads on input I and the step over which that value acted on the
  source of S (an observer: it must pair the increment of x_n with the u that caused it).

Counting steps.  In one macro-step every block takes one fmi2DoStep; a block's step k reads, on
a connection from A, A's output of step k if A has already stepped in this sweep, else of step
k - 1.  So a connection A -> B has the *lag* 0 (Gauss-Seidel, A before B in the order) or 1
(Gauss-Seidel, A after B, and every connection under Jacobi).  A plant's output of step j is
its state at t_(j+1), and it applies over [t_j, t_(j+1)] the input it read at step j.  With
lag(path) the sum of the lags along the cheapest path of connections from one component to
another (blocks pass values on within a step), this gives, for a block C:

    computation:  P = lag(C -> plant) + lag(plant -> C.S) - 1     (plant = source of C.S)
    input:        P = lag(plant -> C.S) + lag(U -> plant) - lag(U -> C.I)   (U = source of C.I)

e.g. the Sec. 4.1 loop: Gauss-Seidel observer, controller, plant: 0 and 0; Jacobi: 1 and 1;
the aircraft (controller -> linearisation -> plant) under Jacobi: 2 and 2.

A value the scenario sets itself is kept (a plant with a dead time of its own, say); where it
differs from the derived one the master warns.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass
from typing import Dict, Iterable, Iterator, List, Optional, Sequence, Tuple
from xml.etree import ElementTree

TOOL = "org.gptc.timing"
KINDS = {"computation": ("parameter", "sample", "output"),
         "input": ("parameter", "input", "sample")}

Connection = Tuple[str, str, str, str]  # source component, variable, destination, variable


@dataclass(frozen=True)
class Rule:
    """One declared timing parameter of a block (see the module docstring): its ``kind``
    ("computation" or "input"), the ``parameter``, and the block's variables the rule names:
    ``sample``, and ``output`` (computation) or ``input`` (input)."""

    kind: str
    parameter: str
    sample: str
    output: str = ""
    input: str = ""


def vendor_elements(md_file, tool: str, tag: str) -> Iterator[ElementTree.Element]:
    """The elements ``tag`` inside the annotation of the tool ``tool`` of a modelDescription.xml
    (``md_file``, a binary file object): FMI 2.0 ``<VendorAnnotations><Tool name="tool">``
    (read up to ModelVariables only), FMI 3.0 ``<Annotations><Annotation type="tool">`` of the
    model description itself (after ModelStructure; the annotations of variables are not
    read)."""
    depth, inside, fmi2, section = 0, False, True, ""
    for event, el in ElementTree.iterparse(md_file, events=("start", "end")):
        if event == "start":
            depth += 1
            if depth == 1:
                fmi2 = not str(el.get("fmiVersion", "")).startswith("3.")
            elif depth == 2:
                if fmi2 and el.tag == "ModelVariables":
                    break
                section = el.tag
            elif depth == 3:
                inside = (section, el.tag) in (("VendorAnnotations", "Tool"),
                                               ("Annotations", "Annotation")) and \
                    el.get("name" if el.tag == "Tool" else "type") == tool
            continue
        if inside and el.tag == tag:
            yield el
        if depth == 3:
            inside = False
        elif depth == 2:
            el.clear()  # (FMI 3.0 reads past the variables)
        depth -= 1


def read_rules(md_file) -> List[Rule]:
    """The timing rules of a modelDescription.xml (``md_file``, a binary file object), read up
    to ModelVariables only; raises ValueError for a malformed rule."""
    rules: List[Rule] = []
    for el in vendor_elements(md_file, TOOL, "Delay"):
        kind = el.get("kind")
        if kind not in KINDS or any(not el.get(a) for a in KINDS[kind]):
            raise ValueError(f"malformed {TOOL} rule {dict(el.attrib)!r}")
        rules.append(Rule(kind=kind, **{a: el.get(a) for a in KINDS[kind]}))
    return rules


def lag(src: str, dst: str, algorithm: str, position: Dict[str, int]) -> int:
    """Steps by which dst, in its step k, reads src's output (0: of step k, 1: of step k-1);
    algorithm: "gauss-seidel" or "jacobi"; position: each component's place in the order."""
    if algorithm == "jacobi" or src == dst:
        return 1
    return 0 if position[src] < position[dst] else 1


def _path_lags(start: str, connections: Sequence[Connection], algorithm: str,
               position: Dict[str, int], first: Optional[str] = None) -> Dict[str, int]:
    """The least total lag of a path of connections from component start to each component it
    reaches (Dijkstra); ``first``: the path leaves start from that output."""
    heap = [(lag(c1, c2, algorithm, position), c2) for c1, v1, c2, _ in connections
            if c1 == start and first in (None, v1)]
    heapq.heapify(heap)
    best: Dict[str, int] = {}
    while heap:
        cost, node = heapq.heappop(heap)
        if node in best:
            continue
        best[node] = cost
        for c1, _, c2, _ in connections:
            if c1 == node and c2 not in best:
                heapq.heappush(heap, (cost + lag(c1, c2, algorithm, position), c2))
    return best


def derive(rules: Dict[str, Iterable[Rule]], order: Sequence[str],
           connections: Sequence[Connection], algorithm: str
           ) -> Tuple[Dict[Tuple[str, str], int], List[str]]:
    """The value of every timing parameter that the connections determine:
    ({(component, parameter): steps}, [problems]).  ``rules``: each component's rules;
    ``order`` is the Gauss-Seidel order; ``algorithm``: "gauss-seidel" or "jacobi"."""
    position = {name: i for i, name in enumerate(order)}
    source = {(c2, v2): (c1, v1) for c1, v1, c2, v2 in connections}
    values: Dict[Tuple[str, str], int] = {}
    problems: List[str] = []
    for comp, comp_rules in rules.items():
        for rule in comp_rules:
            where = f"{comp}.{rule.parameter}"
            if (comp, rule.sample) not in source:
                continue  # nothing sampled: the FMU's default stands
            plant = source[(comp, rule.sample)][0]
            sampled = lag(plant, comp, algorithm, position)
            if rule.kind == "computation":
                acts = _path_lags(comp, connections, algorithm, position, rule.output)
                if plant not in acts:
                    continue  # the output does not reach the sampled component
                value = acts[plant] + sampled - 1
            else:
                if (comp, rule.input) not in source:
                    continue
                writer = source[(comp, rule.input)][0]
                acts = _path_lags(writer, connections, algorithm, position)
                if plant not in acts:
                    continue
                value = sampled + acts[plant] - lag(writer, comp, algorithm, position)
            if value < 0:
                problems.append(f"{where}: the stepping order makes {comp} read a value "
                                f"{-value} step(s) before it exists (reorder the components)")
                continue
            values[(comp, rule.parameter)] = value
    return values, problems
