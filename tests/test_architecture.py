"""The package's shape as docs/architecture.md states it: layers, imports, module and function sizes, and
docstrings. Each test reads the source (or runs import-linter on it) and names what breaks the rule."""

from __future__ import annotations

import ast
import re
import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "gbds"
#: A bound, not a target: modules are split by concept, and one this long most likely holds two.
MAX_MODULE_LINES = 600
MAX_FUNCTION_LINES = 80
MAX_KERNEL_LINES = 120
NUMBA_DECORATORS = {"entry", "helper", "inlined", "higher_order", "lean"}


def modules() -> list[Path]:
    return sorted(PACKAGE.rglob("*.py"))


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def packages() -> set[str]:
    return {module_name(p) for p in PACKAGE.rglob("__init__.py")}


def imported_modules(tree: ast.Module) -> Iterator[tuple[int, str, list[str]]]:
    """(line, module, names) of every import in ``tree``, function-level ones included."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name, []
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.lineno, node.module, [a.name for a in node.names]


def test_import_linter_contracts_are_kept() -> None:
    exe = shutil.which("lint-imports", path=str(Path(sys.executable).parent)) or shutil.which("lint-imports")
    assert exe is not None, "lint-imports is missing: install the dev extras (pip install -e '.[dev]')"
    res = subprocess.run(
        [exe, "--config", str(ROOT / "pyproject.toml")], cwd=ROOT, capture_output=True, text=True
    )
    assert res.returncode == 0, res.stdout + res.stderr
    assert "BROKEN" not in res.stdout and "KEPT" in res.stdout


def test_the_public_api_exports_what_the_docs_name() -> None:
    """Every ``gbds.NAME`` of README.md and docs/ that is not a subpackage, and every error of the
    exception family, is in ``gbds.__all__`` (docs/api.md: everything it shows is importable from gbds)."""
    import pkgutil

    import gbds
    from gbds import exceptions

    subpackages = {m.name for m in pkgutil.iter_modules(gbds.__path__)}
    named = set()
    for doc in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        text = re.sub(r'"gbds\.\w+"', "", doc.read_text(encoding="utf-8"))  # entry-point groups
        named |= set(re.findall(r"\bgbds\.([A-Za-z_]\w*)", text)) - subpackages
    errors = {n for n, v in vars(exceptions).items() if getattr(v, "__module__", None) == exceptions.__name__}
    missing = sorted((named | errors) - set(gbds.__all__))
    assert not missing, f"not exported from gbds: {', '.join(missing)}"
    assert all(hasattr(gbds, name) for name in gbds.__all__)


def test_nothing_inside_imports_a_package_init() -> None:
    """Code imports concrete modules: the package and subpackage ``__init__`` files only re-export."""
    pkgs = packages()
    names_of_modules = {module_name(p) for p in modules()}
    offences = []
    for path in modules():
        if path == PACKAGE / "__init__.py":
            continue
        for line, module, names in imported_modules(ast.parse(path.read_text())):
            # "from gbds.robot import model" imports the module, not what the __init__ re-exports
            submodules = names and all(f"{module}.{n}" in names_of_modules for n in names)
            if module in pkgs and not submodules:
                offences.append(f"{path.relative_to(ROOT)}:{line} imports {module}")
    assert not offences, "\n".join(offences)


def test_modules_and_functions_stay_small() -> None:
    offences = []
    for path in modules():
        text = path.read_text()
        if len(text.splitlines()) > MAX_MODULE_LINES:
            offences.append(f"{path.relative_to(ROOT)}: {len(text.splitlines())} lines")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                length = (node.end_lineno or node.lineno) - node.lineno + 1
                kernel = any(ast.unparse(d) in NUMBA_DECORATORS for d in node.decorator_list)
                if length > (MAX_KERNEL_LINES if kernel else MAX_FUNCTION_LINES):
                    offences.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name}: {length} lines")
    assert not offences, "\n".join(offences)


def public_functions(tree: ast.Module) -> Iterator[tuple[ast.FunctionDef, str]]:
    for node in tree.body:
        if isinstance(node, ast.FunctionDef) and not node.name.startswith("_"):
            yield node, node.name
        if isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
            for sub in node.body:
                if isinstance(sub, ast.FunctionDef) and not sub.name.startswith("_"):
                    yield sub, f"{node.name}.{sub.name}"


@pytest.mark.parametrize("path", modules(), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_public_functions_have_google_style_docstrings(path: Path) -> None:
    """A public function says what it takes (``Args:``) and, if it returns a value, what (``Returns:``)."""
    offences = []
    for fn, name in public_functions(ast.parse(path.read_text())):
        decorators = {ast.unparse(d) for d in fn.decorator_list}
        doc = ast.get_docstring(fn) or ""
        params = [a.arg for a in fn.args.posonlyargs + fn.args.args + fn.args.kwonlyargs]
        params = [p for p in params if p not in ("self", "cls")] + [
            a.arg for a in (fn.args.vararg, fn.args.kwarg) if a is not None
        ]
        returns = fn.returns is not None and ast.unparse(fn.returns) != "None"
        if not doc:
            offences.append(f"{name}: no docstring")
        elif "property" not in decorators:
            if params and "Args:" not in doc:
                offences.append(f"{name}: no Args:")
            if returns and "Returns:" not in doc and "Yields:" not in doc:
                offences.append(f"{name}: no Returns:")
    assert not offences, "\n".join(offences)


def test_a_gbds_command_starts_without_the_heavy_optional_imports() -> None:
    # trimesh and scipy.spatial take about 1.5 s to import, most of a first `gbds explore`'s first line:
    # they are imported where volumes or sphere covers are computed, not at gbds's import
    heavy = "('trimesh', 'scipy.spatial')"
    code = f"import sys, gbds.cli.main; print(sorted(m for m in {heavy} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
