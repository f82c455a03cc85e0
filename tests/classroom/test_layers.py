"""The classroom sits on top of the pipeline: nothing below imports it, only its bus module
imports Zenoh, the simulator is imported only by the simulated classroom (`uwbloc.classroom_sim`,
for the CLI, the benchmark and the tests), never by the classroom itself; the pipeline is touched
from one adapter module. (tests/test_layering.py checks the package-wide rules.)"""
from __future__ import annotations

import ast
from pathlib import Path

import uwbloc

PACKAGE = Path(uwbloc.__file__).parent
CLASSROOM = PACKAGE / "classroom"
SIMULATED = PACKAGE / "classroom_sim"


def imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: resolve against the module's package
                parts = path.relative_to(PACKAGE.parent).with_suffix("").parts[:-node.level]
                out.add(".".join([*parts, node.module] if node.module else parts))
            elif node.module:
                out.add(node.module)
    return out


def test_nothing_below_the_classroom_imports_it() -> None:
    for path in PACKAGE.rglob("*.py"):
        rel = path.relative_to(PACKAGE)
        if rel.parts[0] in ("classroom", "classroom_sim", "cli", "bench"):
            continue
        bad = {m for m in imports(path) if m.startswith("uwbloc.classroom")}
        assert not bad, (rel, bad)


def test_zenoh_only_in_the_bus_and_the_simulator_only_in_the_simulated_classroom() -> None:
    for path in [*CLASSROOM.rglob("*.py"), *SIMULATED.rglob("*.py")]:
        mods = imports(path)
        if path.name != "bus.py":
            assert not {m for m in mods if m.split(".")[0] == "zenoh"}, path
        if path.is_relative_to(CLASSROOM):
            simulator = ("uwbloc.sim", "uwbloc.scenario", "uwbloc.classroom_sim")  # uwbloc.sim* covers sim_session
            assert not {m for m in mods if m.startswith(simulator)}, path
    assert any(m.startswith("uwbloc.sim.") for m in imports(SIMULATED / "world.py"))  # the reader sees them


def test_one_adapter_touches_the_pipeline() -> None:
    users = {path.name for path in CLASSROOM.rglob("*.py")
             if {m for m in imports(path) if m.startswith(("uwbloc.pipeline", "uwbloc.estimate"))}}
    assert users == {"pipeline_link.py"}, users
