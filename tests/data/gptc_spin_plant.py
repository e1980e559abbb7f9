"""A plant FMU whose step from t >= spin_at never ends, in Python (tests/faulty_fmus.py): the
main thread of a host stays in the FMU's Python code, taking and releasing the GIL, as a block
with a runaway loop would."""

from pythonfmu import DefaultExperiment

from gptc_fmi.slave import GptcSlave, chain_unit


class SpinPlant(GptcSlave):
    description = "A chain plant stand-in whose steps from spin_at on never end (a test fault)"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.parameter("spin_at", 0.5, "s", "time from which a step never ends")
        self.input("u", 0.0, "1/s3", "plant input (unused)")
        for i in range(1, 6):
            self.output(f"x{i}", 0.0, chain_unit(i), f"chain state x{i} (held at 0)")
        self.output("d", 0.0, "1/s3", "disturbance (0)")

    def step(self, current_time, step_size):
        while current_time >= self.spin_at:
            pass
