"""The package's layering as the README states it: each layer imports only from the layers before it, the
core never asks what kind of port it holds, and nothing in it knows about a checkout or the tests."""
import ast
import pathlib

import pytest

import snailctl

PACKAGE = pathlib.Path(snailctl.__file__).parent
ORDER = ["errors", "observer", "wire", "gait", "design", "simboard", "urlhandler", "board", "experiment", "plot", "cli"]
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
