"""The package's layering as the README states it: each layer imports only from the layers before it, the
core never asks what kind of port it holds, and nothing in it knows about a checkout or the tests."""
import ast
import pathlib

import pytest

import snailctl

PACKAGE = pathlib.Path(snailctl.__file__).parent
ORDER = ["errors", "observer", "wire", "textfile", "gait", "table", "model", "design", "simboard", "urlhandler", "board",
         "live", "video", "experiment", "serve", "plot", "cli"]
SOURCES = sorted(PACKAGE.rglob("*.py"))


def layer_of(path):
    return path.relative_to(PACKAGE).parts[0].removesuffix(".py")


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_a_layer_imports_only_the_layers_before_it(path):
    layer = layer_of(path)
    if layer in ("__init__", "__main__"):
        return
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level:
            pytest.fail(f"{path.name}: relative import (use snailctl.<layer>)")
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("snailctl."):
            target = node.module.split(".")[1]
            assert ORDER.index(target) <= ORDER.index(layer), f"{layer} imports {node.module}"


def module_of(path):
    parts = path.relative_to(PACKAGE).with_suffix("").parts
    return ".".join(("snailctl",) + (parts[:-1] if parts[-1] == "__init__" else parts))


MODULES = {module_of(p) for p in SOURCES}


def imports_in(text):
    """Every snailctl module a source imports, at the top or inside a function (`from snailctl.x import y`
    counts snailctl.x.y where that is a module)."""
    out = set()
    for node in ast.walk(ast.parse(text)):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("snailctl"):
            names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
        out |= {n for n in names if n in MODULES}
    return out


def find_circle(graph):
    """One import circle in `graph` (module -> modules it imports) as a list, or None. A package's
    __init__ importing its own modules is not a circle."""
    done, path = set(), []

    def visit(m):
        if m in path:
            return path[path.index(m):] + [m]
        if m in done:
            return None
        path.append(m)
        for n in sorted(graph.get(m, ())):
            if not n.startswith(m + ".") and (found := visit(n)):
                return found
        path.pop()
        done.add(m)
        return None

    return next((c for m in sorted(graph) if (c := visit(m))), None)


def test_no_import_circle_in_the_package():
    graph = {module_of(p): imports_in(p.read_text()) - {module_of(p)} for p in SOURCES}
    assert find_circle(graph) is None


def test_the_circle_check_sees_imports_inside_functions():
    inside = imports_in("def f():\n    from snailctl.table.sampling import knots\n")
    assert inside == {"snailctl.table.sampling"}
    graph = {"snailctl.table.build": {"snailctl.table.fidelity"}, "snailctl.table.fidelity": {"snailctl.table.build"}}
    assert find_circle(graph) == ["snailctl.table.build", "snailctl.table.fidelity", "snailctl.table.build"]
    assert find_circle({"snailctl.gait": {"snailctl.gait.schedule"}, "snailctl.gait.schedule": set()}) is None


def test_every_layer_is_in_the_order():
    assert {layer_of(p) for p in SOURCES} - {"__init__", "__main__"} == set(ORDER)


@pytest.mark.parametrize("needle", ["hasattr(", "parents[2]", "REPO_ROOT", "OPENED", "protocol/vectors", "from tests", "import tests"])
def test_no_probe_checkout_path_or_test_registry_in_the_package(needle):
    hits = [str(p.relative_to(PACKAGE)) for p in SOURCES if needle in p.read_text()]
    assert hits == []


def test_the_core_never_prints_or_exits():
    for path in SOURCES:
        if layer_of(path) in ("cli", "__main__"):
            continue
        tree = ast.parse(path.read_text())
        calls = {n.func.id for n in ast.walk(tree) if isinstance(n, ast.Call) and isinstance(n.func, ast.Name)}
        attrs = {(n.func.value.id, n.func.attr) for n in ast.walk(tree)
                 if isinstance(n, ast.Call) and isinstance(n.func, ast.Attribute) and isinstance(n.func.value, ast.Name)}
        assert "print" not in calls and ("sys", "exit") not in attrs, path.name
