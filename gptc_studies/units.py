"""Units of the paper's chain quantities, which the FMUs cannot declare (FMI 2.0 units are
static, and these depend on parameters and connections; README, Modelling choices: units).

A chain of order n has x_i = d^(i-1) x1 / dt^(i-1) in [x1]/s^(i-1) and u, d, F, d_hat in
[x1]/s^n.  The blocks see two units of x1: the *plant* unit B (the unit the FMU feeding the
controller's x1 declares: 1 for the dimensionless chain of Sec. 4.1, rad for the aircraft) and the
*chain* unit C = unit_scale B in which the controller and the observer compute (deg when
unit_scale = 180/pi and B = rad; B when unit_scale = 1).  So:

- ChainPlant, CChainPlant (x1 dimensionless): u, d and the disturbance amplitudes in 1/s^n,
  the unmatched disturbance's in 1/s^du_eq;
- GPTController, FAPTCController, NATCCController: x_i in B/s^(i-1), x1d_dk in B/s^k, delta1,
  rho, rho0, rhoT in C, u, F, d_hat in C/s^n, u_cmd in B/s^n (b dimensionless);
- PTObserver, with x_n in B/s^m (the unit of its source): e_tilde, e_hat0 in C/s^m, d_hat, F, u
  in C/s^(m+1).

A quantity whose unit cannot be told (an unconnected x1, a unit_scale other than 1 and 180/pi)
gets none.
"""

from __future__ import annotations

import math
import re
from typing import Dict, Optional, Tuple

CONTROLLERS = ("GPTController", "FAPTCController", "NATCCController")
PLANTS = ("ChainPlant", "CChainPlant")
OBSERVER = "PTObserver"
_UNIT = re.compile(r"^(1|rad|deg)(?:/s(\d*))?$")

Unit = Tuple[str, int]  # (base "1", "rad" or "deg", power of 1/s)


def parse(unit: Optional[str]) -> Optional[Unit]:
    """(base, k) of a unit "B" or "B/sK" (B one of 1, rad, deg; "B/s" is k = 1); None for any
    other unit.  unit: the FMI unit text."""
    m = _UNIT.match(unit or "")
    if m is None:
        return None
    return m.group(1), 0 if m.group(2) is None and "/" not in unit else int(m.group(2) or 1)


def text(unit: Optional[Unit]) -> str:
    """The FMI-style text of ``unit`` = (base, k): "1", "1/s", "1/s2", "deg/s3", ...; "" for
    None."""
    if unit is None:
        return ""
    base, k = unit
    return base if k == 0 else f"{base}/s" if k == 1 else f"{base}/s{k}"


def chain_base(plant_base: Optional[str], unit_scale: float) -> Optional[str]:
    """The chain unit C of the module docstring from ``plant_base`` (the plant unit B: "1",
    "rad", ... or None) and ``unit_scale``: B for 1, deg for rad and 180/pi; None otherwise."""
    if plant_base is None:
        return None
    if math.isclose(unit_scale, 1.0, rel_tol=1e-12):
        return plant_base
    if plant_base == "rad" and math.isclose(unit_scale, 180.0 / math.pi, rel_tol=1e-9):
        return "deg"
    return None


def _model(comp) -> str:
    md = getattr(comp, "model_description", None)
    return getattr(md, "modelName", "") or ""


def _declared(sc, comp: str, var: str) -> Optional[str]:
    v = sc.components[comp].variables.get(var)
    return getattr(v, "unit", None) if v is not None else None


def _source_unit(sc, comp: str, var: str) -> Optional[Unit]:
    for c1, v1, c2, v2 in sc.connections:
        if (c2, v2) == (comp, var):
            return parse(_declared(sc, c1, v1))
    return None


def chain_units(sc) -> Dict[str, str]:
    """{"component.variable": unit} of the chain quantities of the scenario ``sc`` (module
    docstring), for the paper's blocks; other components contribute nothing."""
    out: Dict[str, str] = {}

    def put(comp, var, unit):
        if unit is not None and unit[0] is not None:
            out[f"{comp}.{var}"] = text(unit)

    for name, comp in sc.components.items():
        model = _model(comp)
        if model in PLANTS:
            n, i = int(comp.start("n")), int(comp.start("du_eq"))
            base = (parse(_declared(sc, name, "x1")) or (None, 0))[0]
            for var in ("u", "d", "d_const", "d_sin_amp", "d_cos_amp", "d_pulse_amp"):
                put(name, var, (base, n))
            if i > 0:
                for var in ("du_const", "du_sin_amp", "du_pulse_amp"):
                    put(name, var, (base, i))
        elif model in CONTROLLERS:
            n = int(comp.start("n"))
            b = (_source_unit(sc, name, "x1") or (None, 0))[0]
            c = chain_base(b, float(comp.start("unit_scale")))
            for i in range(1, n + 1):
                put(name, f"x{i}", (b, i - 1))
                put(name, f"x1d_d{i}", (b, i))
            put(name, "x1d", (b, 0))
            put(name, "u_cmd", (b, n))
            for var in ("delta1", "rho", "rho0", "rhoT"):
                put(name, var, (c, 0))
            for var in ("u", "F", "d_hat"):
                put(name, var, (c, n))
        elif model == OBSERVER:
            b, m = _source_unit(sc, name, "x_n") or (None, 0)
            c = chain_base(b, float(comp.start("unit_scale")))
            put(name, "x_n", (b, m))
            for var in ("e_tilde", "e_hat0"):
                put(name, var, (c, m))
            for var in ("d_hat", "F", "u"):
                put(name, var, (c, m + 1))
    return out


def units(sc, result) -> Dict[str, str]:
    """{column: unit} of every recorded column of ``result``: the unit its FMU declares, else
    the chain unit of :func:`chain_units` ("" if neither).  sc: the scenario; result: the
    Result."""
    from master.run import units_of

    declared = units_of(result, sc)
    derived = chain_units(sc)
    return {name: declared[name] or derived.get(name, "") for name in declared}


def unit_of(sc, comp: str, var: str) -> str:
    """The unit of one variable for a report: the unit its FMU declares, else its chain unit
    (:func:`chain_units`); "" if neither or dimensionless ("1").  sc: the scenario; comp, var:
    the component and the variable."""
    unit = _declared(sc, comp, var) or chain_units(sc).get(f"{comp}.{var}", "")
    return "" if unit == "1" else unit
