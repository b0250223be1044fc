"""No import loops between the project's modules.

Each module of the Python packages in ``ros2_ws/src`` (tipover_core, tipover_ros, tipover_sim,
tipover_predictor) is parsed with :mod:`ast`, without importing it; every ``import`` and
``from ... import`` statement, also those inside functions and under ``TYPE_CHECKING``,
becomes an edge to the project module it names. A loop in that graph fails the test, with the
modules that form it. Importing a submodule runs its parent package's ``__init__`` too; that
implicit edge is not counted, or every package whose ``__init__`` imports a submodule would
be a loop.
"""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[2] / "ros2_ws" / "src"


def project_modules(src: Path) -> dict[str, tuple[Path, bool]]:
    """Dotted name -> (file, is a package) for every module of the packages under ``src``.

    A package is a directory ``src/<distribution>/<package>/`` with an ``__init__.py``.
    """
    modules: dict[str, tuple[Path, bool]] = {}
    for init in sorted(src.glob("*/*/__init__.py")):
        top = init.parent
        for path in sorted(top.rglob("*.py")):
            parts = list(path.relative_to(top.parent).with_suffix("").parts)
            is_package = parts[-1] == "__init__"
            name = ".".join(parts[:-1] if is_package else parts)
            modules[name] = (path, is_package)
    return modules


def import_graph(modules: dict[str, tuple[Path, bool]]) -> dict[str, set[str]]:
    """Module -> the project modules its import statements name."""
    graph: dict[str, set[str]] = {}
    for name, (path, is_package) in modules.items():
        package = name if is_package else name.rpartition(".")[0]
        deps: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            if isinstance(node, ast.Import):
                deps.update(alias.name for alias in node.names if alias.name in modules)
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:  # relative: up (level - 1) packages from this one
                    anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join([*anchor, base] if base else anchor)
                for alias in node.names:
                    if f"{base}.{alias.name}" in modules:  # from package import submodule
                        deps.add(f"{base}.{alias.name}")
                    elif base in modules:
                        deps.add(base)
        deps.discard(name)
        graph[name] = deps
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One loop of the graph as ``[a, b, ..., a]``, or ``None`` if it has none (depth first)."""
    done: set[str] = set()
    for start in sorted(graph):
        if start in done:
            continue
        path, stack = [start], [iter(sorted(graph[start]))]
        while stack:
            nxt = next(stack[-1], None)
            if nxt is None:
                done.add(path.pop())
                stack.pop()
            elif nxt in path:
                return [*path[path.index(nxt) :], nxt]
            elif nxt not in done:
                path.append(nxt)
                stack.append(iter(sorted(graph[nxt])))
    return None


def test_the_packages_have_no_import_loop() -> None:
    modules = project_modules(SRC)
    tops = {name.split(".")[0] for name in modules}
    assert {"tipover_core", "tipover_predictor"} <= tops, f"found only {sorted(tops)}"
    assert "tipover_predictor.studies.cache" in modules
    cycle = find_cycle(import_graph(modules))
    assert cycle is None, "import loop: " + " -> ".join(cycle or [])


def test_a_loop_through_a_function_level_or_relative_import_is_found(tmp_path: Path) -> None:
    pkg = tmp_path / "dist" / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from pkg.sub import b\n")
    (pkg / "sub" / "b.py").write_text("def f():\n    from .. import a\n")
    (pkg / "c.py").write_text("import pkg.a\n")
    graph = import_graph(project_modules(tmp_path))
    assert graph["pkg.a"] == {"pkg.sub.b"} and graph["pkg.c"] == {"pkg.a"}
    assert graph["pkg.sub.b"] == {"pkg.a"}
    assert find_cycle(graph) == ["pkg.a", "pkg.sub.b", "pkg.a"]
    (pkg / "sub" / "b.py").write_text("def f():\n    from pkg import sub\n")  # its own package
    assert find_cycle(import_graph(project_modules(tmp_path))) is None
