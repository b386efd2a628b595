"""The package's layers and the scripts' imports: the import-linter contracts of pyproject.toml hold, a wrong import
breaks them, and the entry scripts import the package, never each other, without editing sys.path."""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = sorted((ROOT / "src").glob("*.py"))
LINT = shutil.which("lint-imports") or str(Path(sys.executable).with_name("lint-imports"))


def lint(package_parent: Path) -> subprocess.CompletedProcess:
    """lint-imports with the project's contracts, over the `deepcurrents` package found under package_parent."""
    env = dict(os.environ, PYTHONPATH=str(package_parent))
    return subprocess.run([LINT, "--no-cache", "--no-logo", str(ROOT / "pyproject.toml")], check=False,
                          cwd=package_parent, env=env, capture_output=True, text=True, timeout=120)


def test_the_layer_and_cycle_contracts_hold():
    proc = lint(ROOT / "src")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "2 kept, 0 broken" in proc.stdout


@pytest.mark.parametrize("module, line, broken", [
    ("geometry/curves.py", "from deepcurrents.training import build",
     "deepcurrents.geometry is not allowed to import deepcurrents.training"),
    ("data/sampling.py", "from deepcurrents.data import minimal", "No cycles are allowed in deepcurrents.data"),
    ("current.py", "import deepcurrents.meshing", "deepcurrents.current is not allowed to import deepcurrents.meshing"),
])
def test_a_wrong_import_even_inside_a_function_breaks_a_contract(tmp_path, module, line, broken):
    shutil.copytree(ROOT / "src" / "deepcurrents", tmp_path / "deepcurrents",
                    ignore=shutil.ignore_patterns("__pycache__"))
    path = tmp_path / "deepcurrents" / module
    path.write_text(path.read_text() + f"\n\ndef _wrong():\n    {line}  # noqa\n")
    proc = lint(tmp_path)
    assert proc.returncode != 0 and broken in proc.stdout, proc.stdout


def _imports(tree: ast.Module):
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.module.split(".")[0]


def test_the_scripts_import_the_package_never_each_other_and_leave_sys_path_alone():
    names = {p.stem for p in SCRIPTS}
    for script in SCRIPTS:
        tree = ast.parse(script.read_text())
        assert not names & set(_imports(tree)), f"{script.name} imports another script"
        touches = [n for n in ast.walk(tree) if isinstance(n, ast.Attribute) and n.attr == "path"
                   and isinstance(n.value, ast.Name) and n.value.id == "sys"]
        assert not touches, f"{script.name} edits sys.path (the package is installed by make install)"
