"""The house rules the code can check about itself: no import cycle between any two modules, no
function over 100 lines and no module over 600 (GUIDE.md), and in the layout (``laminate/layout``),
no function over 60 lines and no module over 400. The layers themselves are the import-linter
contracts of pyproject.toml (``lint-imports``, run by ``make test``)."""

from __future__ import annotations

import ast
from pathlib import Path

import grimp
import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("laminate", "export", "kinematics", "drawing")
CODE = PACKAGES + ("bench", "tests")
MAX_FUNCTION_LINES = 100
MAX_MODULE_LINES = 600
# The layout's stages are read in order by a newcomer: tighter there (issue 23).
LAYOUT = "laminate/layout/"
MAX_LAYOUT_FUNCTION_LINES = 60
MAX_LAYOUT_MODULE_LINES = 400
# Files that still break a limit, each with the reason it is allowed for now. The lead shrinks
# this list; an entry whose file keeps the limits fails the test, so it cannot go stale.
TOO_LONG_FOR_NOW: dict[str, str] = {}


def _broken(text: str, max_module: int = MAX_MODULE_LINES, max_function: int = MAX_FUNCTION_LINES) -> list[str]:
    """What a module's source breaks: its length, each function over the limit."""
    broken = []
    lines = len(text.splitlines())
    if lines > max_module:
        broken.append(f"module of {lines} lines")
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            assert node.end_lineno is not None  # ast.parse sets it
            length = node.end_lineno - node.lineno + 1
            if length > max_function:
                broken.append(f"{node.name}() of {length} lines (line {node.lineno})")
    return broken


def _sizes() -> dict[str, list[str]]:
    """Every project file that breaks a limit -> what it breaks."""
    out = {}
    for folder in CODE:
        for path in sorted((ROOT / folder).rglob("*.py")):
            name = path.relative_to(ROOT).as_posix()
            limits = (MAX_LAYOUT_MODULE_LINES, MAX_LAYOUT_FUNCTION_LINES) if name.startswith(LAYOUT) else ()
            broken = _broken(path.read_text(encoding="utf-8"), *limits)
            if broken:
                out[name] = broken
    return out


def test_no_function_over_100_lines_and_no_module_over_600_nor_over_60_and_400_in_the_layout():
    sizes = _sizes()
    new = {path: what for path, what in sizes.items() if path not in TOO_LONG_FOR_NOW}
    assert not new, f"over the limits: {new}"
    stale = sorted(set(TOO_LONG_FOR_NOW) - set(sizes))
    assert not stale, f"within the limits now, take them off TOO_LONG_FOR_NOW: {stale}"


def test_the_size_check_sees_long_functions_and_modules():
    body = "\n".join(f"    x{i} = {i}" for i in range(MAX_FUNCTION_LINES))
    assert _broken(f"class A:\n    def long(self):\n    {body.replace(chr(10), chr(10) + '    ')}\n") == [
        f"long() of {MAX_FUNCTION_LINES + 1} lines (line 2)"]
    assert _broken("def short():\n    pass\n") == []
    assert _broken("x = 1\n" * (MAX_MODULE_LINES + 1)) == [f"module of {MAX_MODULE_LINES + 1} lines"]
    layout_body = "\n".join(f"    x{i} = {i}" for i in range(MAX_LAYOUT_FUNCTION_LINES))
    assert _broken(f"def f():\n{layout_body}\n", MAX_LAYOUT_MODULE_LINES, MAX_LAYOUT_FUNCTION_LINES) == [
        f"f() of {MAX_LAYOUT_FUNCTION_LINES + 1} lines (line 1)"]
    assert _broken(f"def f():\n{layout_body}\n") == []


@pytest.fixture(scope="module")
def graph() -> grimp.ImportGraph:
    return grimp.build_graph(*PACKAGES)


def _cycles(graph: grimp.ImportGraph) -> list[str]:
    """Each import that closes a cycle, as the chain back to its importer."""
    cycles = []
    for module in sorted(graph.modules):
        for imported in sorted(graph.find_modules_directly_imported_by(module)):
            if graph.chain_exists(imported, module):
                chain = graph.find_shortest_chain(imported, module)
                assert chain is not None  # there is one
                cycles.append(" -> ".join((module,) + tuple(chain)))
    return cycles


def test_no_module_imports_itself_through_others(graph):
    """No cycle anywhere, function-level imports included, also between a package and its own
    modules (which import-linter's acyclic_siblings, comparing siblings, does not see)."""
    cycles = _cycles(graph)
    assert not cycles, "import cycles:\n" + "\n".join(cycles)


def test_the_cycle_check_sees_a_cycle_through_a_package(graph):
    graph.add_import(importer="laminate.app.cli.build", imported="laminate.app.cli")  # what a command importing `app` did
    try:
        assert "laminate.app.cli -> laminate.app.cli.build -> laminate.app.cli" in _cycles(graph)
    finally:
        graph.remove_import(importer="laminate.app.cli.build", imported="laminate.app.cli")
    assert not _cycles(graph)


LAYOUT_STAGES = ("linkage", "regions", "lanes", "routes", "layers")


def _stage_of(module: str) -> str | None:
    """The layout stage a module of ``laminate.layout`` belongs to (None: base, build, coupon)."""
    parts = module.split(".")
    return parts[2] if len(parts) > 3 and parts[2] in LAYOUT_STAGES else None


def _calls_into_earlier_stages() -> list[str]:
    """Every name a stage imports from an earlier stage that is not a type (a class, read off the
    imported module): a helper called back instead of the result handed on."""
    import importlib

    out = []
    for path in sorted((ROOT / LAYOUT).rglob("*.py")):
        module = ".".join(path.relative_to(ROOT).with_suffix("").parts)
        stage = _stage_of(module)
        if stage is None:
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if not (isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("laminate.layout.")):
                continue
            other = _stage_of(node.module)
            if other is None or other == stage:
                continue
            source = importlib.import_module(node.module)
            out += [f"{module} -> {node.module}.{a.name}" for a in node.names
                    if not isinstance(getattr(source, a.name), type) and not a.name.isupper()]
    return out


def test_a_layout_stage_uses_an_earlier_stage_only_through_the_result_it_was_handed():
    """From an earlier stage a stage imports its result's types (and named constants), never a
    helper to call: what two stages share lives in laminate.layout.base, below both."""
    calls = _calls_into_earlier_stages()
    assert not calls, "stages calling back into earlier stages' helpers:\n" + "\n".join(calls)
