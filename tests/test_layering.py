"""The package's layering, read from its own imports (every import statement, also the ones
inside functions): layers run one way, production never reaches the simulator, library code
neither imports the command line nor prints. And the hardware run path, as a user starts it,
loads no simulator module."""
from __future__ import annotations

import ast
import json
import subprocess
import sys
import textwrap
from collections.abc import Iterator
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "host" / "uwbloc"

#: Units (top-level modules and subpackages of uwbloc) that may use the simulator: the
#: simulator itself, what sets it up or runs it (a flight, a simulated classroom), the
#: benchmarks, and the command line.
SIMULATOR_SIDE = {"sim", "scenario", "sim_setup", "sim_session", "classroom_sim", "bench", "cli", "__main__"}


def _modules() -> dict[str, Path]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = ("uwbloc",) + path.relative_to(PACKAGE).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


MODULES = _modules()


def _resolve(name: str) -> str | None:
    """The module `name` is, or the package it lives in."""
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


def _targets(module: str, node: ast.Import | ast.ImportFrom) -> Iterator[str]:
    if isinstance(node, ast.Import):
        for alias in node.names:
            if alias.name.split(".")[0] == "uwbloc" and (t := _resolve(alias.name)):
                yield t
        return
    if node.level:
        here = module.split(".") if MODULES[module].name == "__init__.py" else module.split(".")[:-1]
        base = ".".join(here[:len(here) - node.level + 1] + ([node.module] if node.module else []))
    else:
        base = node.module or ""
    if base.split(".")[0] != "uwbloc":
        return
    for alias in node.names:  # `from pkg import submodule` depends on the submodule
        t = _resolve(f"{base}.{alias.name}")
        if t is not None:
            yield t


def _graph() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {m: set() for m in MODULES}
    for module, path in MODULES.items():
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                graph[module].update(t for t in _targets(module, node) if t != module)
    return graph


def _unit(module: str) -> str:
    return module.split(".")[1] if "." in module else ""


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one member (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


GRAPH = _graph()


def _unit_graph() -> dict[str, set[str]]:
    units: dict[str, set[str]] = {}
    for a, targets in GRAPH.items():
        units.setdefault(_unit(a), set()).update(_unit(b) for b in targets if _unit(b) != _unit(a))
    units.pop("", None)
    for targets in units.values():
        targets.discard("")  # uwbloc/__init__.py (the version) is imported by anyone
    return units


def test_the_import_reader_sees_known_edges() -> None:
    # Guards the test itself: a reader that missed imports would find no cycle anywhere.
    assert "uwbloc.estimate.localizer" in GRAPH["uwbloc.pipeline.runner"]          # absolute
    assert "uwbloc.pipeline.poller" in GRAPH["uwbloc.pipeline.runner"]             # relative
    assert "uwbloc.plots.style" in GRAPH["uwbloc.plots.error"]                      # from . import x
    assert "uwbloc.sim_session" in GRAPH["uwbloc.cli.sim_cmd"]                      # inside a function
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_module_cycles() -> None:
    assert _cycles(GRAPH) == []


def test_no_package_cycles() -> None:
    assert _cycles(_unit_graph()) == []


def test_production_never_reaches_the_simulator() -> None:
    units = _unit_graph()
    for unit in sorted(set(units) - SIMULATOR_SIDE):
        seen, todo = set(), [unit]
        while todo:
            u = todo.pop()
            for v in units.get(u, ()):
                if v not in seen:
                    seen.add(v)
                    todo.append(v)
        simulator = {"sim", "scenario", "sim_setup", "sim_session", "classroom_sim"}
        assert not seen & simulator, f"uwbloc.{unit} reaches the simulator"


def test_only_the_command_line_imports_the_command_line() -> None:
    for module, targets in GRAPH.items():
        if _unit(module) not in ("cli", "__main__"):
            assert not {t for t in targets if _unit(t) == "cli"}, f"{module} imports the CLI"


def _is_main_guard(node: ast.AST) -> bool:
    return isinstance(node, ast.If) and isinstance(node.test, ast.Compare) \
        and isinstance(node.test.left, ast.Name) and node.test.left.id == "__name__"


def test_library_code_does_not_print() -> None:
    offenders = []
    for module, path in MODULES.items():
        if _unit(module) in ("cli", "__main__"):
            continue
        tree = ast.parse(path.read_text())
        guarded = {id(n) for g in ast.walk(tree) if _is_main_guard(g) for n in ast.walk(g)}
        for node in ast.walk(tree):
            if id(node) in guarded:
                continue
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "print":
                offenders.append(f"{module}:{node.lineno} print()")
            if isinstance(node, ast.Attribute) and node.attr == "stderr" \
                    and isinstance(node.value, ast.Name) and node.value.id == "sys":
                offenders.append(f"{module}:{node.lineno} sys.stderr")
    assert offenders == []


RUN_PATH = textwrap.dedent("""
    import json, sys
    from uwbloc.cli.main import main
    code = main(sys.argv[1:])
    print(json.dumps({"code": code, "sim": sorted(m for m in sys.modules
                                                  if m.split(".")[:2] in (["uwbloc", "sim"], ["uwbloc", "scenario"],
                                                                          ["uwbloc", "sim_setup"],
                                                                          ["uwbloc", "sim_session"]))}))
""")


@pytest.mark.parametrize("uri", ["radio://0/80/2M/E7E7E7E7E7", "udp://127.0.0.1:notaport"])
def test_the_hardware_run_path_loads_no_simulator_module(tmp_path: Path, uri: str) -> None:
    anchors = tmp_path / "anchors.yaml"
    anchors.write_text("".join(f"{i}: {{x: {x}, y: {y}, z: {z}}}\n" for i, (x, y, z) in
                               enumerate([(0, 0, 0.2), (0, 6, 0.2), (6, 0, 0.2), (6, 6, 0.2), (2, 3, 2.9)], 1)))
    config = tmp_path / "host.yaml"
    config.write_text("host:\n  method: ekf\n  poll_period_ms: 15\n")
    # No Crazyradio here (or a malformed URI): the command fails where it would open the link,
    # after the CLI, the host settings, the anchors and the link code are loaded.
    proc = subprocess.run([sys.executable, "-c", RUN_PATH, "run", "--uri", uri, "--anchors", str(anchors),
                           "--config", str(config), "--duration", "0.1", "--quiet"],
                          capture_output=True, text=True, timeout=120)
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    assert result["code"] == 2, proc.stderr
    assert result["sim"] == []
