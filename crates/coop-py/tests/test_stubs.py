"""The hand-written stubs (``_coop.pyi``) say what the extension module
holds: every public name and member of ``coop._coop`` is declared, every
declared one exists, and ``coop.__all__`` lists what the package exports."""

from __future__ import annotations

import ast
from pathlib import Path

import coop
import coop._coop as ext

STUB = Path(coop.__file__).with_name("_coop.pyi")


def _tree() -> ast.Module:
    return ast.parse(STUB.read_text())


def test_every_name_of_the_module_is_declared_and_back():
    tree = _tree()
    declared = {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    declared |= {
        n.target.id
        for n in tree.body
        if isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name) and not n.target.id.startswith("__")
    }
    runtime = {n for n in dir(ext) if not n.startswith("__")}
    # Private classes of the stub (`_Policy`) are typing protocols only.
    typing_only = {n for n in declared - runtime if n.startswith("_")}
    assert declared - typing_only == runtime


def test_every_member_of_each_class_is_declared_and_back():
    base = set(dir(Exception)) | set(dir(OSError))
    for node in _tree().body:
        if not isinstance(node, ast.ClassDef) or not hasattr(ext, node.name):
            continue
        cls = getattr(ext, node.name)
        declared = {b.name for b in node.body if isinstance(b, ast.FunctionDef)}
        for name in declared:
            assert hasattr(cls, name), f"{node.name}.{name} is declared but missing"
        public = {n for n in dir(cls) if not n.startswith("_") and n not in base}
        assert public <= declared, f"{node.name}: undeclared {sorted(public - declared)}"


def test_the_stub_all_is_the_module_and_the_package_exports_it():
    tree = _tree()
    stub_all = next(
        ast.literal_eval(n.value)
        for n in tree.body
        if isinstance(n, ast.Assign) and any(getattr(t, "id", None) == "__all__" for t in n.targets)
    )
    assert set(stub_all) == {n for n in dir(ext) if not n.startswith("__")} | {"__version__"}
    # Helpers the package wraps rather than exports: coop.sweep and the
    # `coop` command (coop._cli.main); and the strategy and observation
    # part names, which coop.env exports.
    wrapped = {"sweep_rows", "cli", "BUILTIN_STRATEGIES", "OBSERVE_PARTS"}
    public = {n for n in stub_all if not n.startswith("_") or n == "__version__"} - wrapped
    assert public <= set(coop.__all__), sorted(public - set(coop.__all__))
