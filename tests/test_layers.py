"""The package's layers (docs/architecture.md): no module imports from a layer above its own,
at the top of the file or inside a function."""

import ast
from pathlib import Path

import discodance

ROOT = Path(discodance.__file__).parent
# bottom to top; a module may import its own layer and those below
LAYERS = ["core", "envs", "skills", "agents", "objectives", "methods", "config compat", "presets", "eval", "training",
          "api bench sweep report cli"]
LEVEL = {name: i for i, layer in enumerate(LAYERS) for name in layer.split()}


def layer_of(module: str) -> str:
    """``discodance.training.engine`` -> ``training``; a name the front door defines (``discodance.__version__``)
    belongs to the top layer, since ``discodance/__init__.py`` imports the API."""
    part = module.split(".")[1]
    return part if part in LEVEL else "cli"


def package_of(path: Path) -> str:
    return ".".join(["discodance", *path.relative_to(ROOT).parts[:-1]])


def imports(path: Path, package: str) -> list[tuple[str, int]]:
    """The discodance modules a file of ``package`` imports, with their line numbers."""
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found += [(alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # relative: resolve against the file's package
                base = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1] + ([base] if base else []))
            found += [(f"{base}.{alias.name}" if base == "discodance" else base, node.lineno) for alias in node.names]
    return [(name, line) for name, line in found if name.startswith("discodance.")]


def test_every_module_belongs_to_a_layer():
    for path in ROOT.rglob("*.py"):
        if path.parent != ROOT or path.name != "__init__.py":
            assert path.relative_to(ROOT).parts[0].removesuffix(".py") in LEVEL, path


def test_no_module_imports_from_a_layer_above_its_own():
    upward = []
    for path in sorted(ROOT.rglob("*.py")):
        if path == ROOT / "__init__.py":  # the package's front door imports what it offers
            continue
        own = path.relative_to(ROOT).parts[0].removesuffix(".py")
        for name, line in imports(path, package_of(path)):
            if LEVEL[layer_of(name)] > LEVEL[own]:
                upward.append(f"{path.relative_to(ROOT)}:{line} imports {name}")
    assert not upward, "\n".join(upward)


def test_the_check_sees_imports_inside_functions_and_relative_ones(tmp_path):
    source = tmp_path / "x.py"
    source.write_text("import os\n\ndef f():\n    from discodance.training import trainer\n    from ..eval import plots\n"
                      "    from . import maze2d\n")
    assert imports(source, "discodance.envs") == [("discodance.training", 4), ("discodance.eval", 5),
                                                  ("discodance.envs", 6)]
