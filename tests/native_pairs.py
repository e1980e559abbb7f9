"""A Python FMU and its twin (its native replacement, tests/native_fmu/, or its FMI 3.0 build,
tests/gptc_fmi/test_fmi3_blocks.py) stepped side by side with the same parameters, inputs and
step sizes; a C FMU rebuilt from its sources."""

from pathlib import Path

import numpy as np

from fmu_slaves import instantiate, instantiate3


def variables_of(md):
    """What a native FMU must share with the Python FMU it replaces, per model variable of the
    model description ``md``: name, value reference, type, causality, variability, initial,
    start, unit and description."""
    return [(v.name, v.valueReference, v.type, v.causality, v.variability, v.initial,
             v.start, v.unit, v.description) for v in md.modelVariables]


def entered(path, name, parameters, messages=None):
    """(model description, {name: variable}, FMU2Slave) of the FMU at ``path`` instantiated as
    ``name``, set up from t = 0 with ``parameters`` ({name: value}) and in initialisation mode;
    ``messages``: a list its log messages are appended to (None: fmpy's logger)."""
    md, fmu = instantiate(path, name, messages)
    vrs = {v.name: v for v in md.modelVariables}
    fmu.setupExperiment(startTime=0.0)
    for key, value in parameters.items():
        setter = fmu.setInteger if vrs[key].type == "Integer" else fmu.setReal
        setter([vrs[key].valueReference], [value])
    fmu.enterInitializationMode()
    return md, vrs, fmu


def pair(python_fmu, native_fmu, parameters, messages=None):
    """[(model description, {name: variable}, FMU2Slave)] of the Python FMU and the native FMU
    (paths), both initialised (:func:`entered`, then fmi2ExitInitializationMode)."""
    out = []
    for kind, path in (("python", python_fmu), ("native", native_fmu)):
        md, vrs, fmu = entered(path, f"{kind}_{Path(path).stem}", parameters, messages)
        fmu.exitInitializationMode()
        out.append((md, vrs, fmu))
    return out


def side_by_side(fmus, inputs, steps, free=True, outputs=None):
    """Step both FMUs of ``fmus`` (:func:`pair`) with the same inputs(k) -> {name: value} and
    step sizes (``steps``: a list of h); (the largest |difference| of any output after any step
    and after initialisation, how many outputs changed over the run: so the run did
    something); ``free``: terminate and free both after; ``outputs``: the names of the outputs
    compared (None: every output)."""
    worst, first, last = 0.0, None, None
    t = 0.0
    for k, h in enumerate([None] + steps):
        rows = []
        values = inputs(k) if h is not None else None
        for md, vrs, fmu in fmus:
            if h is not None:
                fmu.setReal([vrs[n].valueReference for n in values], list(values.values()))
                fmu.doStep(t, h)
            outs = [v.valueReference for v in md.modelVariables if v.causality == "output"
                    and (outputs is None or v.name in outputs)]
            rows.append(np.array(fmu.getReal(outs)))
        t = t + h if h is not None else t
        worst = max(worst, float(np.max(np.abs(rows[0] - rows[1]))))
        first = rows[0] if first is None else first
        last = rows[0]
    if free:
        for _, _, fmu in fmus:
            fmu.terminate()
            fmu.freeInstance()
    return worst, int(np.sum(first != last))


class Fmi3Twin:
    """The FMI 3.0 FMU at ``path`` seen through the variables of its FMI 2.0 twin (model
    description ``md2``): setReal, getReal, doStep, terminate and freeInstance as FMU2Slave's,
    so :func:`side_by_side` steps the two alike.  An element x_i of a chain array (FMI 2.0: the
    variable x<i>, x<i>_0, kick_x<i>, x1d_d<i>) is element i of the FMI 3.0 array (x, x_0,
    kick_x, x1d_d); elements beyond n are not set.  Instantiated as ``name`` with the chain
    order ``n`` set in configuration mode (None: its default; ignored by a block without n);
    ``messages``: as :func:`fmu_slaves.instantiate3`'s."""

    def __init__(self, path, md2, name, n=None, messages=None):
        self.md, self.fmu = instantiate3(path, name, messages)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.names2 = {v.valueReference: v.name for v in md2.modelVariables}
        size = self.vars.get("n")
        if size is not None and n is not None:
            self.fmu.enterConfigurationMode()
            self.fmu.setUInt64([size.valueReference], [n])
            self.fmu.exitConfigurationMode()
        self.n = self.fmu.getUInt64([size.valueReference])[0] if size is not None else 0
        self.arrays = {v.name: list(self.fmu.getFloat64([v.valueReference], nValues=self.n))
                       for v in self.md.modelVariables if v.dimensions}

    def where(self, name):
        """(FMI 3.0 variable, index in its array or None) of the FMI 2.0 variable ``name``; the
        index is None too for an element beyond n (then not set)."""
        if name in self.vars:
            return self.vars[name], None
        for at, c in enumerate(name):  # x3 -> x[3], x3_0 -> x_0[3], x1d_d3 -> x1d_d[3]
            if c.isdigit() and name[:at] + name[at + 1:] in self.arrays:
                return self.vars[name[:at] + name[at + 1:]], int(c) - 1
        raise KeyError(name)

    def setReal(self, vrs, values):
        """Set the FMI 2.0 variables of value references ``vrs`` to ``values``."""
        changed = set()
        for vr, value in zip(vrs, values):
            var, i = self.where(self.names2[vr])
            if var.dimensions:
                if i < self.n:
                    self.arrays[var.name][i] = value
                    changed.add(var.name)
            elif var.type == "Int32":
                self.fmu.setInt32([var.valueReference], [int(value)])
            elif var.causality != "structuralParameter":  # (n: set at instantiation)
                self.fmu.setFloat64([var.valueReference], [value])
        for name in sorted(changed):
            self.fmu.setFloat64([self.vars[name].valueReference], self.arrays[name])

    def set(self, values):
        """Set the FMI 2.0 variables of ``values`` ({name: value})."""
        by_name = {name: vr for vr, name in self.names2.items()}
        self.setReal([by_name[k] for k in values], list(values.values()))

    def getReal(self, vrs):
        """The values of the FMI 2.0 variables of value references ``vrs`` (within n)."""
        out = []
        for vr in vrs:
            var, i = self.where(self.names2[vr])
            if var.dimensions:
                out.append(self.fmu.getFloat64([var.valueReference], nValues=self.n)[i])
            else:
                out.append(self.fmu.getFloat64([var.valueReference])[0])
        return out

    def doStep(self, t, h):
        """fmi3DoStep from ``t`` over ``h``."""
        self.fmu.doStep(t, h)

    def terminate(self):
        """fmi3Terminate."""
        self.fmu.terminate()

    def freeInstance(self):
        """fmi3FreeInstance."""
        self.fmu.freeInstance()


def rebuilt_from_sources(fmu, tmp_path):
    """The FMU at ``fmu`` rebuilt from its sources alone ("c-code": fmpy's own build,
    fmpy.build.build_platform_binary, CMake, Release) into a zip under ``tmp_path``; None when
    cmake is not installed."""
    import shutil
    import zipfile

    if shutil.which("cmake") is None:
        return None
    from fmpy.build import build_platform_binary

    unzipped = Path(tmp_path) / "sources_only"
    with zipfile.ZipFile(fmu) as z:
        for item in z.namelist():
            if not item.startswith("binaries/"):
                z.extract(item, unzipped)
    (Path(tmp_path) / "build").mkdir()
    build_platform_binary(str(unzipped.resolve()), build_dir=str(Path(tmp_path) / "build"))
    return Path(shutil.make_archive(str(Path(tmp_path) / "rebuilt"), "zip", unzipped))
