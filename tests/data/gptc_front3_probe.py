"""Front3Probe: a small pythonfmu3 slave for the FMI 3.0 front library's tests
(tests/gptc_fmi/test_fmi3_boundary.py); its module name is unique in the project.

``n`` (UInt64, structural parameter, 1..8) sizes the Float64 arrays ``x0`` (parameter) and
``x`` (output): each step adds ``h * u`` to every element (``u`` a scalar input); ``y`` is the
sum of ``x``.  ``fail_at``: do_step raises RuntimeError from that time on.  ``k`` (Int32),
``big`` (Int64), ``flag`` (Boolean) and ``label`` (String) are parameters of the other types.
"""

from pythonfmu3 import (Boolean, Dimension, Fmi3Causality, Fmi3Initial, Fmi3Slave,
                        Fmi3Variability, Float64, Int32, Int64, String, UInt64)

FIXED = dict(causality=Fmi3Causality.parameter, variability=Fmi3Variability.fixed,
             initial=Fmi3Initial.exact)


class _Array(Float64):
    """A Float64 array of one dimension, the structural parameter ``size_vr`` (no numpy)."""

    def __init__(self, name, size_vr, **kwargs):
        super().__init__(name, **kwargs)
        self._dimensions = [Dimension(valueReference=str(size_vr))]


class Front3Probe(Fmi3Slave):
    """The probe slave (module docstring)."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.n, self._x0, self._x = 2, [1.0, 2.0], [1.0, 2.0]
        self.u, self.fail_at, self.k, self.big, self.flag, self.label = \
            0.0, 1e300, 3, 2**40, True, "probe"
        self.time_ = 0.0
        self.register_variable(Float64("time", causality=Fmi3Causality.independent,
                                       variability=Fmi3Variability.continuous,
                                       getter=lambda: self.time_))
        self.register_variable(UInt64("n", start=2, causality=Fmi3Causality.structuralParameter,
                                      variability=Fmi3Variability.fixed,
                                      initial=Fmi3Initial.exact, getter=lambda: self.n,
                                      setter=self._set_n))
        n_vr = self.vars[len(self.vars) - 1].value_reference
        self.register_variable(_Array("x0", n_vr, start=[1.0, 2.0], getter=lambda: self._x0,
                                      setter=self._set_x0, **FIXED))
        self.register_variable(_Array("x", n_vr, causality=Fmi3Causality.output,
                                      variability=Fmi3Variability.continuous,
                                      initial=Fmi3Initial.calculated,
                                      getter=lambda: list(self._x),
                                      setter=lambda v: setattr(self, "_x", list(v))))
        self.register_variable(Float64("u", start=0.0, causality=Fmi3Causality.input,
                                       variability=Fmi3Variability.continuous))
        self.register_variable(Float64("y", causality=Fmi3Causality.output,
                                       variability=Fmi3Variability.continuous,
                                       initial=Fmi3Initial.calculated,
                                       getter=lambda: sum(self._x)))
        self.register_variable(Float64("fail_at", start=1e300, **FIXED))
        self.register_variable(Int32("k", start=3, **FIXED))
        self.register_variable(Int64("big", start=2**40, **FIXED))
        self.register_variable(Boolean("flag", start=True, **FIXED))
        self.register_variable(String("label", start="probe", **FIXED))

    def _set_n(self, value):
        if not 1 <= int(value) <= 8:
            raise ValueError(f"n must lie in 1..8, got {value}")
        self.n = int(value)
        self._x0 = [float(i + 1) for i in range(self.n)]
        self._x = list(self._x0)

    def _set_x0(self, values):
        if len(values) != self.n:
            raise ValueError(f"{len(values)} values for x0, n is {self.n}")
        self._x0 = [float(v) for v in values]

    def exit_initialization_mode(self):
        self._x = list(self._x0)

    def do_step(self, current_time, step_size):
        if current_time >= self.fail_at:
            raise RuntimeError(f"probe failure at t = {current_time:g}")
        self._x = [v + step_size * self.u for v in self._x]
        self.time_ = current_time + step_size
        return True
