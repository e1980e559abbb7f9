"""FMU parameters of the aircraft (Table 2, qbar, tau) shared by AircraftPlant (the true vehicle)
and FeedbackLinearization (the nominal one)."""

from dataclasses import fields

from gptc.aircraft import AircraftParameters

_UNIT = {"S": "m2", "L": "m", "qbar": "Pa", "tau": "s"}
_TEXT = {"S": "reference area", "L": "reference length", "qbar": "dynamic pressure (Q = qbar S L)",
         "tau": "servo time constant (eq. 5)"}


def declare_vehicle(slave, which: str) -> None:
    """Register one parameter per field of AircraftParameters, with Table 2 defaults, on the
    ``slave`` (a GptcSlave); ``which``: the vehicle the descriptions name ("true", "nominal")."""
    for f in fields(AircraftParameters):
        unit = _UNIT.get(f.name, "kg.m2" if f.name.startswith("J") else "1")
        text = _TEXT.get(f.name, f"{'inertia' if f.name.startswith('J') else 'moment coefficient'}"
                                 f" {f.name} (Table 2)")
        slave.parameter(f.name, f.default, unit, f"{which} vehicle: {text}")


def vehicle_of(slave) -> AircraftParameters:
    """The AircraftParameters of the ``slave``'s values of the parameters
    :func:`declare_vehicle` registered."""
    return AircraftParameters(**{f.name: getattr(slave, f.name) for f in fields(AircraftParameters)})
