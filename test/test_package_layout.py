"""The import arrows of docs/design.md sec. 9, read from the source: tools -> {sim, controller} -> bridge.

Every import statement counts, also the ones inside functions (a lazy import is still a
dependency); only imports under ``if TYPE_CHECKING:`` are left out, since they never run.
"""

from __future__ import annotations

import ast
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("quad_msgs_bridge", "quad_controller", "quad_sim", "quad_tools", "quad_estimators")
# Which of our packages each may import (besides itself).
ALLOWED = {
    "quad_msgs_bridge": set(),
    "quad_controller": {"quad_msgs_bridge"},
    "quad_sim": {"quad_msgs_bridge"},
    "quad_tools": {"quad_msgs_bridge", "quad_controller", "quad_sim", "quad_estimators"},
    # The estimators read the world file's tags and the camera's frames from the simulator's
    # records (scenery, camera), and render offline with it for their measurements.
    "quad_estimators": {"quad_msgs_bridge", "quad_sim"},
}
# The rooms of the simulator, lowest first: a module imports from its own room or lower ones.
SIM_ROOMS = {"": 0, "physics": 1, "sensors": 2, "world": 3, "node": 4}
# The ROS-free core: physics, sensors, filter and PID import no rclpy, so they run and are
# benchmarked without a graph.
ROS_FREE = (
    "quad_sim.errors",
    "quad_sim.state",
    "quad_sim.param_files",
    "quad_sim.physics",
    "quad_sim.sensors",
    "quad_sim.world",
    "quad_controller.complementary",
    "quad_controller.pid",
    "quad_controller.mixer",
    "quad_controller.controller",
    "quad_controller.gains",
    "quad_controller.inputs",
    "quad_controller.scenario",
    "quad_msgs_bridge.rotations",
    "quad_estimators.fiducial",
    "quad_estimators.fiducial_bench",
    "quad_estimators.rgbd_odometry",
    "quad_estimators.odometry_bench",
    "quad_controller.position_fusion",
)


def module_files() -> Iterator[tuple[str, Path]]:
    for package in PACKAGES:
        root = REPO / "src" / package
        for path in sorted((root / package).rglob("*.py")):
            parts = path.relative_to(root).with_suffix("").parts
            name = ".".join(parts).removesuffix(".__init__")
            yield name, path


MODULES = dict(module_files())


def _type_checking_block(node: ast.AST) -> bool:
    return isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)


def imports_of(name: str, path: Path) -> set[str]:
    """The absolute names of every module ``name`` imports (relative imports resolved)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    skip: set[int] = set()
    for node in ast.walk(tree):
        if _type_checking_block(node):
            skip.update(id(child) for child in ast.walk(node))
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            found.add(target)
            # "from pkg import module" imports that module
            found.update(f"{target}.{alias.name}" for alias in node.names if f"{target}.{alias.name}" in MODULES)
    return found


IMPORTS = {name: imports_of(name, path) for name, path in MODULES.items()}


def ours(target: str) -> str | None:
    top = target.split(".")[0]
    return top if top in PACKAGES else None


def test_the_source_tree_is_found() -> None:
    for package in PACKAGES:
        assert any(name.startswith(package + ".") for name in MODULES), package
    assert "quad_sim.world.simulator" in MODULES and "quad_tools.cli.fly" in MODULES


@pytest.mark.parametrize("name", sorted(MODULES))
def test_packages_import_only_down(name: str) -> None:
    package = name.split(".")[0]
    wrong = {t for t in IMPORTS[name] if ours(t) not in (None, package) and ours(t) not in ALLOWED[package]}
    assert not wrong, f"{name} imports {sorted(wrong)}: {package} may import only {sorted(ALLOWED[package])}"


def _room(name: str) -> str:
    parts = name.split(".")
    return parts[1] if len(parts) > 2 and parts[1] in SIM_ROOMS else ""


@pytest.mark.parametrize("name", sorted(n for n in MODULES if n.startswith("quad_sim.")))
def test_simulator_rooms_import_only_down(name: str) -> None:
    rank = SIM_ROOMS[_room(name)]
    up = {t for t in IMPORTS[name] if t.startswith("quad_sim.") and SIM_ROOMS[_room(t)] > rank}
    assert not up, f"{name} (room {_room(name) or 'base'}) imports from a higher room: {sorted(up)}"


def _in_core(name: str) -> bool:
    return any(name == core or name.startswith(core + ".") for core in ROS_FREE)


@pytest.mark.parametrize("name", sorted(n for n in MODULES if _in_core(n)))
def test_the_core_imports_no_rclpy(name: str) -> None:
    ros = {t for t in IMPORTS[name] if t == "rclpy" or t.startswith("rclpy.")}
    assert not ros, f"{name} is part of the ROS-free core but imports {sorted(ros)}"


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle of ``graph`` (module -> the modules it imports), or None."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return [*stack[stack.index(nxt) :], nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (cycle := visit(node)):
            return cycle
    return None


def test_no_import_cycles() -> None:
    graph = {n: {t for t in IMPORTS[n] if t in MODULES and t != n} for n in MODULES}
    cycle = find_cycle(graph)
    assert cycle is None, "import cycle: " + " -> ".join(cycle or [])


def test_find_cycle_finds_one_and_only_one() -> None:
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b", "c"}, "b": {"c"}, "c": set()}) is None


def test_relative_imports_are_resolved(tmp_path: Path) -> None:
    module = tmp_path / "mod.py"
    module.write_text(
        "from .state import x\nfrom ..physics import backend\nif TYPE_CHECKING:\n    import rclpy\n"
        "def f():\n    import rclpy.node\n"
    )
    found = imports_of("quad_sim.world.mod", module)
    assert found == {"quad_sim.world.state", "quad_sim.physics", "quad_sim.physics.backend", "rclpy.node"}


@pytest.mark.parametrize("package", PACKAGES)
def test_package_xml_names_exactly_the_packages_imported(package: str) -> None:
    used = {ours(t) for name in MODULES if name.split(".")[0] == package for t in IMPORTS[name]}
    used = {p for p in used if p and p != package}
    root = ET.parse(REPO / "src" / package / "package.xml").getroot()
    declared = {e.text for e in root if e.tag in ("depend", "exec_depend") and e.text in PACKAGES}
    assert declared == used, f"{package}/package.xml declares {sorted(declared)}, the code imports {sorted(used)}"
