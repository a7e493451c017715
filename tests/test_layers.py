"""The import floors of :mod:`skidsteer_env.layers`: every import of the package and of
``agents`` (at module level, inside functions, under ``TYPE_CHECKING``: a circle through an
annotation is still a circle) runs to the same floor or one below, and no modules import each
other in a circle. The checker is tried on a small package of its own first, so that it is
seen to fail."""

from __future__ import annotations

import ast
import re
from pathlib import Path

from skidsteer_env.layers import FLOORS, floor_of

ROOT = Path(__file__).parents[1]


def _module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph(root: Path, packages: tuple[str, ...]) -> dict[str, set[str]]:
    """Module -> the modules of ``packages`` it imports (a name imported from a package is the
    submodule of that name when there is one, else the package itself)."""
    files = {_module_name(p, root): p for pkg in packages for p in (root / pkg).rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for module, path in files.items():
        package = module if path.name == "__init__.py" else module.rpartition(".")[0]
        targets: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                targets.update(a.name for a in node.names)
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join([*up, base] if base else up)
                for a in node.names:
                    sub = f"{base}.{a.name}"
                    targets.add(sub if sub in files else base)
        graph[module] = {t for t in targets if t in files and t != module}
    return graph


def up_imports(graph: dict[str, set[str]]) -> list[str]:
    """Every import that runs up a floor, or from or to a module no floor lists."""
    out = []
    for module, targets in sorted(graph.items()):
        for target in sorted(targets):
            a, b = floor_of(module), floor_of(target)
            if a is None or b is None:
                out.append(f"{module} -> {target}: not on a floor of skidsteer_env.layers")
            elif b > a:
                out.append(f"{module} ({FLOORS[a].name}) -> {target} ({FLOORS[b].name})")
    return out


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_the_checker_finds_an_up_import_and_a_circle(tmp_path):
    pkg = tmp_path / "skidsteer_env"
    (pkg / "config").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "config" / "__init__.py").write_text("from .vehicle import V\n")
    (pkg / "config" / "vehicle.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from skidsteer_env.sim import S\n"
    )
    (pkg / "sim.py").write_text("from skidsteer_env import config\n\ndef f():\n"
                                "    import skidsteer_env.errors\n")  # fmt: skip
    (pkg / "errors.py").write_text("")
    graph = import_graph(tmp_path, ("skidsteer_env",))
    assert graph["skidsteer_env.sim"] == {"skidsteer_env.config", "skidsteer_env.errors"}
    assert up_imports(graph) == [
        "skidsteer_env.config.vehicle (config) -> skidsteer_env.sim (model)"
    ]
    assert circles(graph) == [["skidsteer_env.config", "skidsteer_env.config.vehicle",
                               "skidsteer_env.sim"]]  # fmt: skip


def test_no_import_runs_up_a_floor():
    assert up_imports(import_graph(ROOT, ("skidsteer_env", "agents"))) == []


def test_no_modules_import_each_other_in_a_circle():
    assert circles(import_graph(ROOT, ("skidsteer_env", "agents"))) == []


def test_the_design_draws_the_floors_of_the_code():
    """docs/DESIGN.md lists the floors top down, each with every module the table puts on it."""
    design = (ROOT / "docs" / "DESIGN.md").read_text()
    block = design[design.index("\ninterface ") :]
    block = block[: block.index("```")]
    rows: dict[str, str] = {}
    name = ""
    for line in block.strip("\n").splitlines():
        if not line.startswith(" "):
            name = line.split()[0]
        rows[name] = rows.get(name, "") + " " + line
    assert list(rows) == [f.name for f in reversed(FLOORS)]
    for floor in FLOORS:
        for module in floor.modules:
            assert re.search(rf"(^|[ (]){module}(/|\.py)", rows[floor.name]), (floor.name, module)
