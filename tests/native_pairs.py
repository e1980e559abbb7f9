"""A Python FMU and its native replacement stepped side by side with the same parameters, inputs
and step sizes (tests/native_fmu/); a C FMU rebuilt from its sources."""

from pathlib import Path

import numpy as np

from fmu_slaves import instantiate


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


def side_by_side(fmus, inputs, steps, free=True):
    """Step both FMUs of ``fmus`` (:func:`pair`) with the same inputs(k) -> {name: value} and
    step sizes (``steps``: a list of h); (the largest |difference| of any output after any step
    and after initialisation, how many outputs changed over the run: so the run did
    something); ``free``: terminate and free both after."""
    worst, first, last = 0.0, None, None
    t = 0.0
    for k, h in enumerate([None] + steps):
        rows = []
        values = inputs(k) if h is not None else None
        for md, vrs, fmu in fmus:
            if h is not None:
                fmu.setReal([vrs[n].valueReference for n in values], list(values.values()))
                fmu.doStep(t, h)
            outs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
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
