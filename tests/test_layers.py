# SPDX-License-Identifier: MIT
"""Data flows one way: every import of fdcoupling (function-level ones too) goes down the
layers, never up."""

import ast
from pathlib import Path

import fdcoupling

ROOT = Path(fdcoupling.__file__).parent

#: what each layer may import besides itself; the shared modules (the package's version,
#: errors, the DOLFINx import order, the reference data) are open to every layer
SHARED = {"fdcoupling", "errors", "_dolfinx", "_lazy", "data"}
ALLOWED = {
    "meshing": set(),
    "dem": set(),
    "fluid": {"meshing"},
    "coupling": {"meshing", "fluid", "dem"},
    "io": {"meshing", "fluid", "dem", "coupling"},
    "scene": {"meshing", "fluid", "dem", "coupling", "io"},
    "verify": {"meshing", "fluid", "dem", "coupling", "io", "scene"},
    "study": {"meshing", "fluid", "dem", "coupling", "io", "scene", "verify"},
    "cli": {"meshing", "fluid", "dem", "coupling", "io", "scene", "verify", "study"},
}
LAYERS = set(ALLOWED) | SHARED


def layer_of(path: Path) -> str:
    """The layer of a module file of the package."""
    parts = path.relative_to(ROOT).with_suffix("").parts
    return "fdcoupling" if parts == ("__init__",) else parts[0]


def imported_layers(source: str, package: str) -> list[tuple[int, str]]:
    """(line, layer) of every fdcoupling import in ``source``, anywhere in it; ``package``
    is the dotted package of the module (for relative imports)."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parent = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(parent + ([base] if base else []))
            # `from fdcoupling import meshing` imports a layer by name
            names = ([f"{base}.{alias.name}" for alias in node.names] if base == "fdcoupling"
                     else [base])
        else:
            continue
        for name in names:
            parts = name.split(".")
            if parts[0] != "fdcoupling":
                continue
            target = parts[1] if len(parts) > 1 and parts[1] in LAYERS else "fdcoupling"
            found.append((node.lineno, target))
    return found


def violations(path: Path, source: str) -> list[str]:
    layer = layer_of(path)
    if layer in SHARED:
        allowed = SHARED  # shared modules import nothing of the layers
    else:
        allowed = ALLOWED[layer] | SHARED | {layer}
    package = ".".join(("fdcoupling",) + path.relative_to(ROOT).parent.parts)
    return [f"{path.relative_to(ROOT.parent)}:{line} ({layer}) imports {target}"
            for line, target in imported_layers(source, package) if target not in allowed]


def test_no_module_imports_a_layer_above_its_own():
    files = sorted(ROOT.rglob("*.py"))
    assert len(files) > 40
    found = [v for f in files for v in violations(f, f.read_text())]
    assert not found, "\n".join(found)


def test_the_check_sees_function_level_relative_and_package_imports():
    # the three leaks the layering was introduced against (all inside functions once)
    leaks = {
        "dem/bench.py": "def f():\n    from fdcoupling.verify.report import Metric\n",
        "scene/output.py": "def f():\n    from fdcoupling.verify.report import read_csv\n",
        "coupling/forcing.py": "def f():\n    from fdcoupling.scene.schema import default\n",
        "fluid/x.py": "from .. import coupling\n",
        "meshing.py": "import fdcoupling.fluid.projection\n",
        "dem/y.py": "from fdcoupling import coupling\n",
    }
    for name, source in leaks.items():
        assert violations(ROOT / name, source), name
    assert not violations(ROOT / "coupling/z.py", "from fdcoupling.dem import DEM\n")
