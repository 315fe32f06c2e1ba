"""The config is typed where it is passed (docs/modal.md, "The modal contract"): in the modal, RC and design
layers no parameter or field that carries a config object (``config``, ``cfg``, ``*_config``, ``*_cfg``) is
left without a type or typed ``Any``.  Reference: the source itself, read with Python's ``ast``."""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "slabtrack"
PACKAGES = ("modal", "rc", "design")


def _is_config(name: str) -> bool:
    return name in ("config", "cfg") or name.endswith(("_config", "_cfg"))


def _untyped(annotation: ast.expr | None) -> bool:
    return annotation is None or ast.unparse(annotation) in ("Any", "object", "typing.Any")


def test_config_parameters_and_fields_are_typed():
    bad = []
    for pkg in PACKAGES:
        for path in sorted((SRC / pkg).rglob("*.py")):
            tree = ast.parse(path.read_text(encoding="utf-8"))
            for node in ast.walk(tree):
                if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                    a = node.args
                    for arg in a.posonlyargs + a.args + a.kwonlyargs:
                        if _is_config(arg.arg) and _untyped(arg.annotation):
                            bad.append(f"{path.relative_to(SRC)}:{node.lineno} {node.name}({arg.arg})")
                elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
                    if _is_config(node.target.id) and _untyped(node.annotation):
                        bad.append(f"{path.relative_to(SRC)}:{node.lineno} field {node.target.id}")
    assert not bad, "untyped config:\n" + "\n".join(bad)
