"""Block AircraftPlant: attitude dynamics of the aerospace aircraft with first-order servos
(Sec. 2.2, eqs. 3-6, Table 2), in SI units (radians).

A thin adapter over :class:`gptc.aircraft.Aircraft` (the FMUs: plant_fmu/gptc_aircraft_plant.py,
FMI 2.0, and gptc_aircraft_plant3.py, FMI 3.0).  Its parameters are the TRUE vehicle (a
scenario sets them apart from the nominal ones of FeedbackLinearization).  Input: the servo
commands delta_c, held over each step and integrated with RK4.  Outputs at each
communication point: sigma = (alpha, beta, bank) with their exact first, second and third time
derivatives (the chain states x1, x2, x3 of each channel and, for diagnosis, x3' with the held
delta_c), the body rates and the deflections.  Optional deflection and rate limits (beyond the
paper; 0 = off) saturate the command and log a warning when they first act on an axis, and a
state jump (kick) tests the global claim (both :mod:`gptc.events`).
"""


from gptc.aircraft import Aircraft, angle_derivatives
from gptc.chain import check_substeps
from gptc.disturbance import Disturbance
from gptc.events import Kick, ServoLimits

from .block import Block, Experiment
from .vehicle import declare_vehicle, vehicle_of

ANGLES = ("alpha", "beta", "bank")
RATES = ("wx", "wy", "wz")
SERVOS = ("dx", "dy", "dz")
COMMANDS = tuple(f"{s}_c" for s in SERVOS)  # the servo-command inputs
_MOMENT_TERMS = (("const", "N.m"), ("sin_amp", "N.m"), ("sin_freq", "rad/s"),
                 ("sin_phase", "rad"), ("cos_amp", "N.m"), ("cos_freq", "rad/s"),
                 ("cos_phase", "rad"), ("pulse_amp", "N.m"), ("pulse_start", "s"),
                 ("pulse_width", "s"))
_INITIAL = {"alpha": 0.28658, "beta": 0.0, "bank": 0.83881}  # 16.42 deg, 0, 48.06 deg


class AircraftPlantBlock(Block):
    """The aircraft plant's variables and steps (module docstring); keyword arguments: the
    adapter's."""

    description = "Aerospace aircraft attitude dynamics with first-order servos (Sec. 2.2, eqs. 3-6)"
    default_experiment = Experiment(start_time=0.0, stop_time=2.0, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        declare_vehicle(self, "true")
        self.int_parameter("substeps", 2, "RK4 sub-steps per communication step")
        self.parameter("delta_max", 0.0, "rad", "deflection limit |delta| (0 = off)")
        self.parameter("delta_rate_max", 0.0, "rad/s", "deflection rate limit (0 = off)")
        for name in ANGLES:
            self.parameter(f"{name}_0", _INITIAL[name], "rad", f"initial {name}")
        for name in RATES:
            self.parameter(f"{name}_0", 0.0, "rad/s", f"initial body rate {name}")
        for name in SERVOS:
            self.parameter(f"{name}_0", 0.0, "rad", f"initial deflection {name}")
        for axis in "xyz":
            for term, unit in _MOMENT_TERMS:
                self.parameter(f"Md{axis}_{term}", 1.0 if term.endswith("freq") else 0.0, unit,
                               f"external moment Md{axis}: {term.replace('_', ' ')}")
        self.parameter("kick_time", 0.0, "s", "time of the state jump (if any)")
        for name in ANGLES:
            self.parameter(f"kick_{name}", 0.0, "rad", f"jump of {name} at kick_time")
        for name in RATES:
            self.parameter(f"kick_{name}", 0.0, "rad/s", f"jump of {name} at kick_time")
        for name in SERVOS:
            self.input(f"{name}_c", 0.0, "rad", f"servo command {name}_c (eq. 5)")
        for name in ANGLES:
            self.output(name, _INITIAL[name], "rad", f"attitude angle {name} (chain x1)")
            for k, unit in ((1, "rad/s"), (2, "rad/s2"), (3, "rad/s3")):
                what = "chain x%d" % (k + 1) if k < 3 else "x3' with the held delta_c (truth)"
                self.output(f"{name}_d{k}", 0.0, unit, f"d^{k} {name}/dt^{k} ({what})")
        for name in RATES:
            self.output(name, 0.0, "rad/s", f"body rate {name}")
        for name in SERVOS:
            self.output(name, 0.0, "rad", f"deflection {name}")
        for axis in "xyz":
            self.output(f"Md{axis}", 0.0, "N.m", f"external moment Md{axis}(t) (truth)")
        self.model = None
        self.applied = [0.0, 0.0, 0.0]

    def initialize(self):
        check_substeps(self.substeps)
        moments = [Disturbance(**{term: getattr(self, f"Md{axis}_{term}") for term, _ in _MOMENT_TERMS})
                   for axis in "xyz"]
        self.model = Aircraft(vehicle_of(self), moments)
        self.limits = ServoLimits(self.delta_max, self.delta_rate_max, self.model.p.tau, SERVOS)
        self.x = [getattr(self, f"{n}_0") for n in ANGLES + RATES + SERVOS]
        self.kick = Kick(self.kick_time, [getattr(self, f"kick_{n}") for n in ANGLES + RATES]
                         + [0.0] * 3)
        self._publish(self.t0)

    def step(self, current_time, step_size):
        self.finite_inputs(*COMMANDS)
        if self.kick.due(current_time, step_size):
            self.x = self.kick.apply(self.x)
        self.applied, warnings = self.limits.apply(
            [getattr(self, c) for c in COMMANDS], self.x[6:], current_time)
        for line in warnings:
            self.warn(line)
        self.x = self.model.step(current_time, step_size, self.x, self.applied, self.substeps)
        self._publish(current_time + step_size)

    def internal_state(self):
        return {"x": list(self.x), "applied": list(self.applied), "kicked": self.kick.done,
                "limited": sorted(self.limits.limited)}

    def restore_internal(self, state):
        if (len(state["x"]), len(state["applied"])) != (9, 3) or \
                not set(state["limited"]) <= set(SERVOS):
            raise ValueError("not an aircraft state: 9 states, 3 applied commands and the "
                             "limited servos among dx, dy, dz expected")
        self.x, self.applied = list(state["x"]), list(state["applied"])
        self.kick.done, self.limits.limited = state["kicked"], set(state["limited"])

    def _publish(self, t):
        derivatives = angle_derivatives(self.model.angle_jets(t, self.x, self.applied))
        for name, values in zip(ANGLES, derivatives):
            setattr(self, name, values[0])
            for k in (1, 2, 3):
                setattr(self, f"{name}_d{k}", values[k])
        for i, name in enumerate(RATES + SERVOS):
            setattr(self, name, self.x[3 + i])
        for axis, m in zip("xyz", self.model.md):
            setattr(self, f"Md{axis}", m(t))
