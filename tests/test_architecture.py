"""The package's layers, checked from the one table of docs/architecture.md.

Each layer may import the layers below it and the shared bottom modules, never one above;
no module imports another module's private name; the numerical core imports no edge library;
the table lists exactly the modules there are. Static checks read the source with `ast` (no
imports, so they take well under a second); one subprocess checks what ``import pllsway``
loads.
"""

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "pllsway"
DOC = ROOT / "docs" / "architecture.md"


def _layer_table():
    """{layer name: [modules]} in layer order, from the table under '## Layers'."""
    text = DOC.read_text(encoding="utf-8").split("## Layers", 1)[1].split("\n## ", 1)[0]
    layers = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) >= 3 and cells[0].isdigit():
            assert int(cells[0]) == len(layers), f"layer numbers out of order: {line}"
            layers[cells[1].strip("`")] = re.findall(r"`(\w+)`", cells[2])
    return layers


TABLE = _layer_table()
#: The layers, lowest first (each may import those before it); the bottom row's modules
#: lie directly in the package and are below every layer.
LAYERS = tuple(name for name in TABLE if name != "bottom")
BOTTOM = tuple(TABLE["bottom"])
#: Libraries the numerical core (bottom to study) must not import.
CORE = LAYERS[: LAYERS.index("study") + 1]
#: (threadpoolctl is not one: the bottom module _threads limits BLAS for every public call.)
EDGE_LIBRARIES = ("matplotlib", "click", "pandas", "tqdm", "ezc3d", "h5py", "distributed")


def _modules():
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC).with_suffix("")
        parts = list(rel.parts)
        yield path, ".".join(parts), parts[:-1]  # the package a relative import starts from


#: Methods of a result that present it (docs/architecture.md, "Results know themselves"):
#: they may import pandas or the plotting module when called, and nothing else may.
PRESENTATION_HOOKS = ("to_dataframe", "plot")


def _hook_imports(tree) -> set:
    """The import nodes inside presentation hooks."""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef) and node.name in PRESENTATION_HOOKS:
            out |= {id(n) for n in ast.walk(node) if isinstance(n, (ast.Import, ast.ImportFrom))}
    return out


def _imports(path: Path, package: list):
    """(absolute module name, imported names) for every pllsway import in `path` (those of
    presentation hooks left out)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    hooks = _hook_imports(tree)
    for node in ast.walk(tree):
        if id(node) in hooks:
            continue
        if isinstance(node, ast.ImportFrom):
            names = [a.name for a in node.names]
            if node.level:
                base = package[: len(package) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
                if node.module is None:  # from . import x: x is a module
                    for n in names:
                        yield f"{mod}.{n}" if mod else n, []
                    continue
                yield mod, names
            elif node.module and node.module.split(".")[0] == "pllsway":
                yield node.module[len("pllsway."):] if "." in node.module else "", names
            else:
                yield "!" + (node.module or ""), names
        elif isinstance(node, ast.Import):
            for a in node.names:
                yield "!" + a.name, []


def _layer(module: str):
    top = module.split(".")[0]
    if top in LAYERS:
        return LAYERS.index(top)
    return -1 if top in BOTTOM else None


MODULES = list(_modules())


def test_presentation_hooks_import_only_pandas_or_the_plots():
    hooked = []
    for path, name, _ in MODULES:
        tree = ast.parse(path.read_text(encoding="utf-8"))
        hooks = _hook_imports(tree)
        for node in ast.walk(tree):
            if id(node) in hooks:
                mod = node.module if isinstance(node, ast.ImportFrom) else node.names[0].name
                hooked.append((name, mod))
                assert mod in ("pandas", "app.plotting"), f"{name}: a hook imports {mod}"
    assert ("model.pll", "app.plotting") in hooked  # the rule is in use, so this can fail


def test_the_table_lists_exactly_the_modules():
    listed = {f"{layer}.{m}" if layer != "bottom" else m
              for layer, mods in TABLE.items() for m in mods}
    there = {name for _, name, _ in MODULES
             if name.split(".")[-1] not in ("__init__", "__main__")}
    assert there - listed == set(), "modules the table of docs/architecture.md does not list"
    assert listed - there == set(), "modules docs/architecture.md lists that do not exist"


@pytest.mark.parametrize("path,name,package", MODULES, ids=[m[1] for m in MODULES])
def test_layers_import_only_downwards(path, name, package):
    if name in ("__init__",):  # the package's front door re-exports the public API
        return
    own = _layer(name)
    for mod, _ in _imports(path, package):
        if mod.startswith("!"):
            lib = mod[1:].split(".")[0]
            if own is not None and own < len(CORE):
                assert lib not in EDGE_LIBRARIES, f"{name} imports {lib}"
            continue
        theirs = _layer(mod)
        assert theirs is not None, f"{name} imports {mod}, which no layer holds"
        assert theirs <= own, f"{name} (layer {LAYERS[own]}) imports {mod}, a layer above"


@pytest.mark.parametrize("path,name,package", MODULES, ids=[m[1] for m in MODULES])
def test_no_private_name_crosses_a_module(path, name, package):
    for mod, names in _imports(path, package):
        private = [n for n in names if n.startswith("_") and not n.startswith("__")]
        if mod.startswith("!") or not private:
            continue
        same_package = mod.rsplit(".", 1)[0] == ".".join(package) and name.startswith(
            ".".join(package))
        # a package's private helper module (model._kernel) may be used inside the package
        assert same_package and mod.split(".")[-1].startswith("_"), \
            f"{name} imports private {private} from {mod}"


def test_nothing_calls_matplotlib_use_at_import():
    for path, name, _ in MODULES:
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in tree.body:  # what runs at import: module-level code, not function bodies
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                continue
            assert "matplotlib.use(" not in ast.unparse(node), name


def test_every_command_has_help():
    from click.testing import CliRunner

    from pllsway.cli import main

    for name, cmd in main.commands.items():
        r = CliRunner().invoke(main, [name, "--help"])
        assert r.exit_code == 0 and cmd.help and len(cmd.help) > 20, name


def test_import_loads_no_heavy_module():
    # import stays light: scipy.signal alone costs ~0.4 s and numba ~0.3 s, and both load on
    # first use (the PLL kernel, filters, Welch); the edge libraries never load with the core
    heavy = ["numba", "scipy.signal", *EDGE_LIBRARIES]
    code = (f"import sys, pllsway; print(','.join(m for m in {heavy!r} if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "", f"import pllsway loads {out}"
