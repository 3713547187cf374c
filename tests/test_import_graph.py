"""The import graph of dvo (docs/architecture.md: data flows one way, no import circles): the imports at each
module's level, read from the source (`if TYPE_CHECKING:` blocks included: a circle of types is a circle), and no
circle among them. Imports inside functions are lazy (`dvo.runner.check_options` imports Lightning only when runs
start; `dvo.datasets` imports a dataset's reader when it is first called) and do not count."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).parents[1] / "dvo"


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _eager_imports(tree: ast.Module) -> list[ast.Import | ast.ImportFrom]:
    """The import statements at module level, also inside module-level `if` and `try` blocks, never inside a
    function or class body."""
    found: list[ast.Import | ast.ImportFrom] = []
    pending: list[ast.stmt] = list(tree.body)
    while pending:
        node = pending.pop()
        if isinstance(node, ast.Import | ast.ImportFrom):
            found.append(node)
        elif isinstance(node, ast.If):
            pending += node.body + node.orelse
        elif isinstance(node, ast.Try):
            pending += node.body + node.orelse + node.finalbody + [s for h in node.handlers for s in h.body]
    return found


def import_graph() -> dict[str, set[str]]:
    """{module: the dvo modules it imports at module level}, every module of the dvo package."""
    paths = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for name, path in paths.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        targets: set[str] = set()
        for node in _eager_imports(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                targets |= {alias.name for alias in node.names}
                continue
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, *([base] if base else [])])
            for alias in node.names:  # `from dvo.data import kitti`: the submodule where there is one
                targets.add(f"{base}.{alias.name}" if f"{base}.{alias.name}" in paths else base)
        graph[name] = {t for t in targets if t in paths and t != name}
    return graph


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for target in sorted(graph[node]):
            if target not in index:
                visit(target)
                low[node] = min(low[node], low[target])
            elif target in on_stack:
                low[node] = min(low[node], index[target])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return found


def test_the_graph_sees_the_imports():
    graph = import_graph()
    assert "dvo.lit.sequence_metrics" in graph["dvo.lit.vo_module"]  # `from dvo.lit.sequence_metrics import ...`
    assert "dvo.core.trajectory" in graph["dvo.trajectory"]  # `from dvo.core import trajectory as files`
    assert "dvo.data.sequence" in graph["dvo.datasets"]  # under `if TYPE_CHECKING:`
    assert "dvo.data.kitti" not in graph["dvo.datasets"]  # imported inside the function that reads a sequence


def test_no_import_circle_among_dvo_modules():
    assert circles(import_graph()) == []


def test_the_readers_do_not_import_the_registry_back():
    """`dvo.datasets` names each dataset's reader (imported when called); a reader names its dataset itself."""
    from dvo import datasets
    from dvo.data import kitti, tum

    graph = import_graph()
    assert "dvo.datasets" not in graph["dvo.data.kitti"] | graph["dvo.data.tum"]
    assert (datasets.KITTI.name, datasets.TUM.name) == (kitti.DATASET, tum.DATASET)


def test_circles_are_found():
    assert circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
