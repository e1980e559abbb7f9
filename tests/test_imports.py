"""The direction of dependency between the packages, and no import circles.

- ``master`` is a generic FMI 2.0 master: it imports nothing of the paper (``gptc``,
  ``gptc_fmi``, ``gptc_studies``) nor the FMU build helpers (``fmu_front``, ``native_fmu``,
  ``cplant_fmu``), at module level or inside a function;
- ``gptc`` (the mathematics) imports no other package of the project; ``gptc_fmi`` (the FMU
  adapters) only ``gptc``;
- ``gptc_studies`` may import all of them and nothing imports it;
- importing every module of ``master`` in a fresh interpreter loads no module of the paper;
- the module-level imports of the project's modules form no circle.
"""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PROJECT = ("master", "gptc", "gptc_fmi", "gptc_studies", "fmu_front", "native_fmu", "cplant_fmu")
ALLOWED = {"master": set(), "gptc": set(), "gptc_fmi": {"gptc"},
           "fmu_front": set(), "native_fmu": {"fmu_front"},
           "cplant_fmu": {"fmu_front", "native_fmu"},
           "gptc_studies": {"master", "gptc", "gptc_fmi", "fmu_front", "cplant_fmu"}}


def modules(package):
    for path in sorted((ROOT / package).rglob("*.py")):
        rel = path.relative_to(ROOT).with_suffix("")
        parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
        yield ".".join(parts), path


def imported(path: Path, module: str, top_level_only: bool):
    """(imported module name, line) of the file's import statements, relative ones resolved."""
    tree = ast.parse(path.read_text(), str(path))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    nodes = tree.body if top_level_only else ast.walk(tree)
    for node in nodes:
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, node.lineno
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module
            for alias in node.names:  # from package import submodule: the submodule
                sub = f"{name}.{alias.name}"
                yield (sub if _is_module(sub) else name), node.lineno


def _is_module(name: str) -> bool:
    path = ROOT.joinpath(*name.split("."))
    return path.with_suffix(".py").is_file() or (path / "__init__.py").is_file()


@pytest.mark.parametrize("package", list(ALLOWED))
def test_each_package_imports_only_what_it_may(package):
    wrong = []
    for module, path in modules(package):
        for name, line in imported(path, module, top_level_only=False):
            top = name.split(".")[0]
            if top in PROJECT and top != package and top not in ALLOWED[package]:
                wrong.append(f"{path.relative_to(ROOT)}:{line} imports {name}")
    assert wrong == []


def test_the_generic_master_loads_nothing_of_the_paper():
    names = [m for m, _ in modules("master") if m != "master.isolate.worker"] + \
        ["master.isolate.worker"]
    code = ("import importlib, sys\n"
            f"for m in {names!r}: importlib.import_module(m)\n"
            "print(' '.join(sorted(m for m in sys.modules if m.split('.')[0] in "
            f"{PROJECT[1:]!r})))\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=300, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == []


def test_no_import_circles():
    """Module-level imports only (an import inside a function runs after its module is
    loaded); ``from package import submodule`` counts as an import of the submodule, an
    import of a name from a package as an import of its __init__."""
    graph = {}
    for package in ALLOWED:
        for module, path in modules(package):
            graph[module] = set()
            for name, _ in imported(path, module, top_level_only=True):
                if name.split(".")[0] in PROJECT:
                    graph[module].add(name)
    graph = {m: {n for n in deps if n in graph and n != m} for m, deps in graph.items()}
    circles, state = [], {}

    def visit(m, stack):
        state[m] = "open"
        for n in sorted(graph[m]):
            if state.get(n) == "open":
                circles.append(" -> ".join(stack[stack.index(n):] + [n]))
            elif n not in state:
                visit(n, stack + [n])
        state[m] = "done"

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])
    assert circles == []
