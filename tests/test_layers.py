"""The three layers and their one direction: harness (library) <- estimators <- workflows (app);
inside estimators, the shared modules (directly in estimators/) import no method's folder.

Every import statement of every module is read with ``ast`` (function-local imports, imports
under ``if``/``try`` included); an import of a package from a higher layer is an upward edge
and fails the test. There is no exception: ``python -m harness`` reaches the application's
command line through the installed project's console script (harness/__main__.py), not by
importing it. Inside ``estimators``, the shared modules (those directly in the package) import
no method's folder: a method builds on them, never the other way.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

#: Layers from the bottom up; a module may import its own layer and those below it.
LAYERS = ("harness", "estimators", "workflows")
#: module -> the higher-layer modules it may import anyway, and why (none)
ALLOWED: dict[str, set[str]] = {}
#: The methods' folders inside estimators (shared modules must not import them).
METHOD_FOLDERS = ("ml", "rdf", "hybrid", "baseline")


def module_name(root: Path, path: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imported_modules(root: Path, path: Path) -> list[tuple[int, str]]:
    """(line, absolute module name) of every import in ``path``, relative ones resolved."""
    tree = ast.parse(path.read_text(), filename=str(path))
    name = module_name(root, path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out: list[tuple[int, str]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.extend((node.lineno, a.name) for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            # `from pkg import sub` may import a submodule: count pkg.sub as well as pkg
            out.append((node.lineno, mod))
            out.extend((node.lineno, f"{mod}.{a.name}") for a in node.names)
    return out


def upward_edges(root: Path, layers: tuple[str, ...] = LAYERS,
                 allowed: dict[str, set[str]] | None = None) -> list[str]:
    """Every import of a higher layer's package, as ``file:line: a -> b``."""
    allowed = ALLOWED if allowed is None else allowed
    rank = {p: i for i, p in enumerate(layers)}
    edges = []
    for layer in layers:
        for path in sorted((root / layer).rglob("*.py")):
            src = module_name(root, path)
            for line, mod in imported_modules(root, path):
                top = mod.split(".")[0]
                if top in rank and rank[top] > rank[layer] and mod not in allowed.get(src, set()):
                    if any(mod.startswith(a + ".") or mod == a for a in allowed.get(src, set())):
                        continue
                    edges.append(f"{path.relative_to(root)}:{line}: {src} -> {mod}")
    return sorted(set(edges))


def test_no_upward_import_in_the_project() -> None:
    assert upward_edges(ROOT) == []


def shared_to_method_edges(root: Path) -> list[str]:
    """Every import of a method's folder (:data:`METHOD_FOLDERS`) by a module directly in
    estimators/, as ``file:line: a -> b``."""
    methods = tuple(f"estimators.{m}" for m in METHOD_FOLDERS)
    edges = []
    for path in sorted((root / "estimators").glob("*.py")):
        src = module_name(root, path)
        for line, mod in imported_modules(root, path):
            if mod in methods or mod.startswith(tuple(m + "." for m in methods)):
                edges.append(f"{path.relative_to(root)}:{line}: {src} -> {mod}")
    return sorted(set(edges))


def test_shared_estimator_modules_import_no_method() -> None:
    assert shared_to_method_edges(ROOT) == []


def test_the_shared_module_check_finds_an_edge(tmp_path: Path) -> None:
    root = _tree(tmp_path, {
        "estimators/__init__.py": "", "estimators/regime.py": "from .ml.features import x\n",
        "estimators/checks.py": "import numpy\n", "estimators/ml/__init__.py": "",
        "estimators/ml/features.py": "from ..checks import y\n",
    })
    assert shared_to_method_edges(root) == [
        "estimators/regime.py:1: estimators.regime -> estimators.ml.features",
        "estimators/regime.py:1: estimators.regime -> estimators.ml.features.x"]


def test_python_m_harness_runs_the_installed_command_line() -> None:
    """No import of the application: the console script the project declares."""
    import subprocess
    import sys

    text = (ROOT / "harness" / "__main__.py").read_text()
    assert "workflows" not in "".join(m for _, m in imported_modules(ROOT, ROOT / "harness" /
                                                                    "__main__.py"))
    assert 'drillstring = "workflows.cli:console"' in (ROOT / "pyproject.toml").read_text()
    r = subprocess.run([sys.executable, "-m", "harness", "--help"], capture_output=True,
                       text=True, cwd=ROOT, timeout=120)
    assert r.returncode == 0 and "estimate" in r.stdout and "compare" in r.stdout, r.stderr
    assert "SCRIPT" in text


def test_each_layer_is_a_package_with_modules() -> None:
    for layer in LAYERS:
        assert (ROOT / layer / "__init__.py").is_file()
        assert len(list((ROOT / layer).rglob("*.py"))) >= 3


def _tree(tmp_path: Path, files: dict[str, str]) -> Path:
    for rel, text in files.items():
        p = tmp_path / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
    return tmp_path


def test_the_check_finds_upward_edges_in_a_synthetic_tree(tmp_path: Path) -> None:
    """A deliberate upward edge of each kind (absolute, relative beyond the package,
    function-local, `from pkg import sub`) is found; downward and same-layer edges are not."""
    root = _tree(tmp_path, {
        "harness/__init__.py": "",
        "harness/fmu.py": "import numpy\nfrom . import record\n",
        "harness/record.py": "def f():\n    from estimators.rdf import estimate\n    return estimate\n",
        "harness/well.py": "from ..workflows import cli\n",
        "harness/noise.py": "from workflows import report\n",
        "harness/__main__.py": "from workflows.cli import main\n",
        "estimators/__init__.py": "from harness.fmu import x\n",
        "estimators/rdf.py": "try:\n    import workflows.cases\nexcept ImportError:\n    pass\n",
        "workflows/__init__.py": "",
        "workflows/cli.py": "import estimators\nfrom harness import fmu\n",
        "workflows/report.py": "from .cli import main\n",
        "workflows/cases.py": "",
    })
    edges = upward_edges(root)
    assert edges == [
        "estimators/rdf.py:2: estimators.rdf -> workflows.cases",
        "harness/__main__.py:1: harness.__main__ -> workflows.cli",
        "harness/__main__.py:1: harness.__main__ -> workflows.cli.main",
        "harness/noise.py:1: harness.noise -> workflows",
        "harness/noise.py:1: harness.noise -> workflows.report",
        "harness/record.py:2: harness.record -> estimators.rdf",
        "harness/record.py:2: harness.record -> estimators.rdf.estimate",
        "harness/well.py:1: harness.well -> workflows",
        "harness/well.py:1: harness.well -> workflows.cli",
    ], edges


def test_relative_import_beyond_the_package_is_resolved(tmp_path: Path) -> None:
    root = _tree(tmp_path, {
        "estimators/__init__.py": "",
        "estimators/ml/__init__.py": "",
        "estimators/ml/study.py": "from ...workflows import cases\n",
        "harness/__init__.py": "", "workflows/__init__.py": "",
        "workflows/cases.py": "", "workflows/a.py": "", "harness/b.py": "", "harness/c.py": "",
        "estimators/d.py": "", "workflows/e.py": "",
    })
    # three dots from estimators.ml.study reach the root: workflows.cases
    assert upward_edges(root) == [
        "estimators/ml/study.py:1: estimators.ml.study -> workflows",
        "estimators/ml/study.py:1: estimators.ml.study -> workflows.cases",
    ]


def test_c_layers_include_only_downwards():
    """The solver core and the FMU instance include no FMI header; the core does not know the
    instance; each FMI layer includes only its own version's headers (docs/design.md, 1.)."""
    src = ROOT / "fmu_src"
    include = re.compile(r'#include\s+[<"]([^>"]+)[>"]')

    def includes(folder: str) -> dict[str, set[str]]:
        return {p.name: set(include.findall(p.read_text())) for p in (src / folder).glob("*.[ch]")}

    for folder in ("core", "fmi", "models"):
        for name, incs in includes(folder).items():
            assert not {i for i in incs if i.startswith(("fmi2", "fmi3"))}, (folder, name, incs)
    for name, incs in includes("core").items():
        assert not incs & {"fmu_model.h", "fmu_instance.h"}, (name, incs)
    for version, other in (("fmi2", "fmi3"), ("fmi3", "fmi2")):
        for name, incs in includes(version).items():
            assert "fmu_instance.h" in incs and not {i for i in incs if i.startswith(other)}
