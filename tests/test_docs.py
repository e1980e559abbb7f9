"""The README and the documentation site cannot rot.

- The site builds with ``mkdocs build --strict`` (a broken link, a missing page or an API
  reference that does not resolve fails it), and the README's own links point at files.
- Every shell command of the README and the pages (fenced ``bash``, ``sh`` and ``console``
  blocks) is executed (the cheap ones: ``--help``, fmpy on one FMU, the README's runs of
  Sec. 4.1 and of its quick start) or validated without running: parsed by the parser of the
  command it calls (``gptc``: gptc_studies.cli.build_parser; ``master/run.py``; mkdocs; a script's
  own ``--help``), with every file it reads existing in the repository or written by an
  earlier command of the same block.  A program the project does not know fails the test.
- Every ``json`` block is validated: a scenario against master/scenario.schema.json and by
  master.scenario.from_dict (its FMUs' modelDescriptions included), a sweep by
  gptc_studies.sweep.spec; each names the file it stands for with ``<!-- file: PATH -->``
  (relative to the repository) on the line before, which fixes what its paths are relative to.
  ``python`` blocks compile.
- The README's quick start, written to a temporary folder as the README says, runs to the end
  and writes the outputs it documents; the README has at most 250 lines.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import re
import shlex
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import List, Optional, Set

import jsonschema
import pytest

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
PAGES = [README] + sorted((ROOT / "docs").rglob("*.md"))
SHELL = ("bash", "sh", "console")

#: options whose value is a file or folder the command writes (not one it reads)
OUTPUT_OPTIONS = {"--output", "--output-dir", "--plot", "--log", "--write-scenario",
                  "--output-file", "--site-dir", "--dest", "--resultFile", "-o"}
#: programs outside the project (host tools a page shows): their file arguments are checked
EXTERNAL = {"/tmp/ecos", "fmuCheck.linux64", "OMSimulator", "fmusim"}
PATH_SUFFIXES = (".json", ".fmu", ".ssp", ".ssd", ".py", ".csv", ".png", ".md", ".lua", ".sh")


@dataclass
class Block:
    """A fenced code block: its page, first line number, language, text and the file a
    ``<!-- file: PATH -->`` line before it names."""
    page: Path
    line: int
    lang: str
    text: str
    file: Optional[str]

    def __str__(self):
        return f"{self.page.relative_to(ROOT)}:{self.line} ({self.lang})"


def blocks(page: Path) -> List[Block]:
    """The fenced blocks of a Markdown page."""
    found, lines = [], page.read_text().split("\n")
    i = 0
    while i < len(lines):
        m = re.match(r"^```(\w*)\s*$", lines[i])
        if not m:
            i += 1
            continue
        j = i + 1
        while not lines[j].startswith("```"):
            j += 1
        before = next((lines[k] for k in range(i - 1, -1, -1) if lines[k].strip()), "")
        hint = re.fullmatch(r"<!-- file: (\S+) -->", before.strip())
        found.append(Block(page, i + 1, m.group(1), "\n".join(lines[i + 1:j]),
                           hint.group(1) if hint else None))
        i = j + 1
    return found


ALL = [b for page in PAGES for b in blocks(page)]


def commands(block: Block) -> List[List[str]]:
    """The commands of a shell block: continuation lines joined, comments dropped, ``&&``
    chains split; each an argv list."""
    text = block.text.replace("\\\n", " ")
    out = []
    for line in text.split("\n"):
        if block.lang == "console":
            if not line.startswith("$ "):
                continue  # output shown in a console transcript
            line = line[2:]
        words = shlex.split(line, comments=True)
        while words:
            cut = words.index("&&") if "&&" in words else len(words)
            out.append(words[:cut])
            words = words[cut + 1:]
    for argv in out:
        bad = [w for w in argv if w in ("|", ";", ">", ">>", "<", "||", "&")]
        assert not bad, f"{block}: {' '.join(argv)}: shell operator {bad[0]!r} (not checked here)"
    return out


class Context:
    """The state of a block while its commands are checked: the current folder (relative to
    the repository), the files and folders earlier commands wrote (to begin with, the files
    the page's json blocks stand for) and the folder where the executed commands run.

    block: the block; run_dir: a mirror of the repository (see :func:`_mirror`)."""

    def __init__(self, block: Block, run_dir: Path):
        self.cwd = Path(".")
        self.created: Set[Path] = {Path(b.file) for b in blocks(block.page) if b.file}
        self.run_dir = run_dir

    def resolve(self, word: str) -> Path:
        return Path(os.path.normpath(self.cwd / word))

    def exists(self, path: Path) -> bool:
        return ((ROOT / path).exists() or path in self.created
                or any(d in path.parents for d in self.created))


def _is_path(word: str) -> bool:
    return (not word.startswith("-") and "://" not in word and not word.startswith("/")
            and ("/" in word or word.endswith(PATH_SUFFIXES)) and "=" not in word)


def check_paths(argv: List[str], ctx: Context, where: str, outputs_at=()) -> None:
    """Every file argument of argv exists (or was written before); the values of OUTPUT_OPTIONS
    and the positions ``outputs_at`` are outputs, recorded as written."""
    written = []
    for k, word in enumerate(argv[1:], start=1):
        opt, _, value = word.partition("=")
        if value and opt in OUTPUT_OPTIONS:
            written.append(ctx.resolve(value))
        elif argv[k - 1] in OUTPUT_OPTIONS or k in outputs_at:
            written.append(ctx.resolve(word))
        elif _is_path(word):
            assert ctx.exists(ctx.resolve(word)), f"{where}: {word} does not exist"
    ctx.created.update(written)


def _parse(parser, args: List[str], where: str) -> None:
    """Parse ``args`` with an argparse parser (``--help`` prints and exits 0); an error fails."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
        try:
            parser.parse_args(args)
        except SystemExit as exc:
            assert exc.code == 0, f"{where}: rejected by its parser:\n{out.getvalue()}"


def _gptc(args: List[str], ctx: Context, where: str) -> None:
    from gptc_studies import cli

    _parse(cli.build_parser(), args, where)
    outputs = (4,) if args[:1] == ["ssp"] else ()  # gptc ssp export SCENARIO SSP
    check_paths(["gptc", *args], ctx, where, outputs)


def _python(argv: List[str], ctx: Context, where: str) -> None:
    if argv[1] == "-m":
        module, rest = argv[2], argv[3:]
        if module == "gptc_studies":
            _gptc(rest, ctx, where)
        elif module == "fmpy":
            check_paths(argv, ctx, where)
            run_here(argv, where, cwd=ctx.run_dir)
        elif module in ("pytest", "venv", "pip"):
            check_paths(argv, ctx, where)
        else:
            pytest.fail(f"{where}: python -m {module}: not a module this test knows")
    elif argv[1] == "-c":
        compile(argv[2], where, "exec")
    else:
        script = ctx.resolve(argv[1])
        assert (ROOT / script).is_file(), f"{where}: {argv[1]} does not exist"
        if script == Path("master/run.py"):
            from master import cli, run

            _parse(cli.command_parser(run), argv[2:], where)
        else:  # a script with its own parser: every option it is given is one of its own
            proc = subprocess.run([sys.executable, str(ROOT / script), "--help"],
                                  capture_output=True, text=True, timeout=120, cwd=ROOT,
                                  env=_env())
            assert proc.returncode == 0, f"{where}: {argv[1]} --help failed: {proc.stderr}"
            for word in argv[2:]:
                if word.startswith("--"):
                    assert word.split("=")[0] in proc.stdout, f"{where}: unknown option {word}"
        check_paths(argv, ctx, where)


def check_command(argv: List[str], ctx: Context, where: str) -> None:
    """Validate (or, for the cheap ones, execute) one command of a block."""
    while argv and re.fullmatch(r"[A-Z_][A-Z0-9_]*=\S*", argv[0]):
        argv = argv[1:]  # environment assignments
    prog = argv[0].removeprefix(".venv/bin/")
    if prog == "gptc":
        _gptc(argv[1:], ctx, where)
    elif prog in ("python", "python3"):
        _python(argv, ctx, where)
    elif prog == "pip":
        assert argv[1:3] == ["install", "-e"], f"{where}: pip {argv[1:]}"
        extra = re.fullmatch(r"\.\[(\w+)\]", argv[3]).group(1)
        pyproject = (ROOT / "pyproject.toml").read_text()
        assert re.search(rf"^{extra} = \[", pyproject, re.M), f"{where}: no extra {extra!r}"
    elif prog == "bash":
        assert (ROOT / ctx.resolve(argv[1])).is_file(), f"{where}: {argv[1]} does not exist"
    elif prog == "mkdocs":
        from mkdocs.__main__ import cli as mkdocs_cli

        mkdocs_cli.make_context("mkdocs", argv[1:])  # a bad option raises click's UsageError
        check_paths(argv, ctx, where)
    elif prog == "mkdir":
        ctx.created.update(ctx.resolve(w) for w in argv[1:] if not w.startswith("-"))
    elif prog == "cd":
        target = ctx.resolve(argv[1])
        assert ctx.exists(target), f"{where}: cd {argv[1]}: no such folder"
        ctx.cwd = target
    elif prog == "chmod" or prog in EXTERNAL:
        check_paths(argv, ctx, where)
    else:
        pytest.fail(f"{where}: {argv[0]}: a program this test does not know")


def _env() -> dict:
    return {**os.environ, "PYTHONPATH": str(ROOT)}


def run_here(argv: List[str], where: str, cwd: Path = ROOT, timeout: float = 300):
    """Execute a command of the pages (``.venv/bin/python`` and ``.venv/bin/gptc`` as this
    interpreter's), in ``cwd``; a non-zero exit fails.  Returns the completed process."""
    prog = argv[0].removeprefix(".venv/bin/")
    if prog == "gptc":
        argv = [sys.executable, "-m", "gptc_studies", *argv[1:]]
    elif prog in ("python", "python3"):
        argv = [sys.executable, *argv[1:]]
    proc = subprocess.run(argv, capture_output=True, text=True, timeout=timeout, cwd=cwd,
                          env=_env())
    assert proc.returncode == 0, f"{where}: exit {proc.returncode}\n{proc.stdout}\n{proc.stderr}"
    return proc


def _mirror(tmp: Path) -> Path:
    """A folder that looks like the repository after the set-up command (its top-level entries
    linked, an out/ folder of its own, as the set-up's run leaves it): commands run there write
    nothing into the repository."""
    for entry in ROOT.iterdir():
        if entry.name not in ("out", ".venv", ".git") and not entry.name.startswith("my."):
            (tmp / entry.name).symlink_to(entry)
    (tmp / "out").mkdir()
    return tmp


SHELL_BLOCKS = [b for b in ALL if b.lang in SHELL]


def test_the_pages_have_shell_and_json_examples():
    """The collection below finds the examples it checks (a fence it cannot read would
    silently check nothing)."""
    assert len(SHELL_BLOCKS) >= 15 and sum(b.lang == "json" for b in ALL) >= 3
    assert {b.page for b in SHELL_BLOCKS} >= {README, ROOT / "docs" / "getting-started.md",
                                              ROOT / "docs" / "interop.md"}


@pytest.mark.parametrize("block", SHELL_BLOCKS, ids=str)
def test_every_shell_command_is_valid(block, built_fmus, tmp_path):
    """Each command of the block parses with the parser of what it calls, and every file it
    reads exists or was written by an earlier command of the block."""
    ctx = Context(block, _mirror(tmp_path))
    for k, argv in enumerate(commands(block)):
        check_command(argv, ctx, f"{block} command {k + 1}: {' '.join(argv)}")


def test_readme_runs_sec41_as_its_setup_command_says(built_fmus, tmp_path):
    """The run that ends the README's set-up command (master/run.py on Sec. 4.1 case (a))
    writes the result and the plot it names."""
    setup = commands(next(b for b in blocks(README) if b.lang == "bash"))
    run = next(argv for argv in setup if "master/run.py" in argv)
    run_here(run, "README set-up", cwd=_mirror(tmp_path))
    assert (tmp_path / "out" / "sec41_case_a.csv").is_file()
    assert (tmp_path / "out" / "sec41_case_a.png").stat().st_size > 0


JSON_BLOCKS = [b for b in ALL if b.lang == "json"]


@pytest.mark.parametrize("block", JSON_BLOCKS, ids=str)
def test_every_json_example_is_valid(block, built_fmus):
    """A scenario passes the schema and master.scenario.from_dict (FMUs included); a sweep
    passes gptc_studies.sweep.spec; both relative to the file the block stands for."""
    assert block.file, f"{block}: no '<!-- file: PATH -->' line before the block"
    data = json.loads(block.text)
    path = ROOT / block.file
    if "components" in data:
        from master import scenario

        schema = json.loads((ROOT / "master" / "scenario.schema.json").read_text())
        jsonschema.validate(data, schema)
        scenario.from_dict(data, base=path.parent, path=path)
    elif "scenario" in data and "parameters" in data:
        from gptc_studies.sweep import spec

        spec.sweep_from_dict(data, base=path.parent, path=path)
    else:
        pytest.fail(f"{block}: neither a scenario nor a sweep")


@pytest.mark.parametrize("block", [b for b in ALL if b.lang == "python"], ids=str)
def test_every_python_example_compiles(block):
    compile(block.text, str(block), "exec")


def test_readme_quick_start_runs_with_the_documented_outputs(built_fmus, tmp_path):
    """my.json, written into a folder that holds the FMUs as the README says, runs with the
    README's command: out/my.csv with time and every recorded variable over the whole run,
    my.png, and a summary line per recorded variable."""
    readme = blocks(README)
    k, scenario_block = next((k, b) for k, b in enumerate(readme) if b.file == "my.json")
    command = next(b for b in readme[k + 1:] if b.lang in SHELL)
    (tmp_path / "fmus").symlink_to(ROOT / "fmus")
    (tmp_path / "my.json").write_text(scenario_block.text)
    [argv] = commands(command)
    proc = run_here(argv, "README quick start", cwd=tmp_path)
    data = json.loads(scenario_block.text)
    with open(tmp_path / "out" / "my.csv") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["time", *data["record"]]
    assert float(rows[-1][0]) == data["experiment"]["stop"]
    assert (tmp_path / "my.png").stat().st_size > 0
    for name in data["record"]:
        assert re.search(rf"^{re.escape(name)}\s", proc.stdout, re.M), name


def test_readme_is_a_front_page():
    lines = README.read_text().count("\n")
    assert lines <= 250, f"README.md has {lines} lines"


def test_readme_links_point_at_files():
    """mkdocs checks the links of the site; the README is outside it."""
    text = README.read_text()
    targets = re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", text)
    assert targets
    missing = [t for t in targets if "://" not in t and not (ROOT / t).exists()]
    assert not missing, missing


def test_the_site_builds_in_strict_mode(built_fmus, tmp_path):
    """mkdocs build --strict: every page, link, image and API reference resolves (the API
    reference reads gptc/_aircraft_generated.py, written by the build)."""
    pytest.importorskip("mkdocs", reason="mkdocs is in the test extra of pyproject.toml")
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir",
                           str(tmp_path / "site")], capture_output=True, text=True,
                          timeout=600, cwd=ROOT, env={**_env(), "NO_MKDOCS_2_WARNING": "1"})
    assert proc.returncode == 0, proc.stderr[-4000:]
    pages = list((tmp_path / "site").rglob("index.html"))
    assert len(pages) >= 20, len(pages)
