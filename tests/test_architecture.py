"""The shape of the code base (docs/architecture.md, "Layers" and "Checks"), read from the source with
:mod:`ast`: imports run downward only, the analysis packages import each other without cycles, no
private name is imported from another module, and modules and functions stay small enough to read.
"""

from __future__ import annotations

import ast
from collections import defaultdict
from functools import cache
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "slabtrack"

#: Rank of each unit (docs/architecture.md, Layers); a module may import its own rank or a lower one.
RANK = {
    "slabtrack": 0, "paper": 0, "types": 0, "units": 0, "errors": 0, "statistics": 0, "jit": 0, "caches": 0,
    "codes": 1,
    "config": 2,
    "io.atomic": 3, "io.tables": 3, "io.figures": 3, "io.results": 3,
    "fe": 4,
    "io.vtk": 5,
    "static": 6, "rc": 6, "modal": 6, "dynamics": 6, "stress": 6,
    "study": 7,
    "design": 8,
    "report": 9,
    "cli": 10,
    "api": 10,  # the documented entry points (docs/api.md), over every layer
    "io": 10,  # the package's own __init__ (re-exports), imported by nothing below the top
    # deprecated aliases of the renamed dynamics modules (they only re-export them)
    "vehicle": 6, "interaction": 6, "irregularity": 6,
}
#: The package's ``__init__`` re-exports the public API lazily (PEP 562 ``__getattr__``): the one import
#: that may go up.
UPWARD_ALLOWED = {("slabtrack", "slabtrack.api")}
#: The analyses share a rank; their package imports must form a DAG.
ANALYSES = {u for u, r in RANK.items() if r == 6}

MAX_MODULE_LINES = 500
MAX_FUNCTION_LINES = 120
#: Modules that are mostly published data (the paper's tables), exempt from the size rule.
DATA_MODULES = {"paper.py"}


def _unit(module: str) -> str:
    parts = module.split(".")
    if len(parts) == 1:
        return "slabtrack"
    if parts[1] == "io" and len(parts) > 2:
        return "io." + parts[2]
    return parts[1]


@cache
def _modules() -> tuple[tuple[str, Path, ast.Module], ...]:
    out = []
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC.parent).with_suffix("")
        name = ".".join(rel.parts)
        if name.endswith(".__init__"):
            name = name[: -len(".__init__")]
        out.append((name, path, ast.parse(path.read_text(encoding="utf-8"))))
    return tuple(out)


def _imports(tree: ast.AST):
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("slabtrack"):
            yield node.module, [a.name for a in node.names], node.lineno
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("slabtrack"):
                    yield a.name, [], node.lineno


def test_every_unit_has_a_rank():
    units = {_unit(name) for name, _, _ in _modules()}
    assert units <= set(RANK), f"add to RANK (and to docs/architecture.md): {sorted(units - set(RANK))}"


def test_imports_run_downward_only():
    """docs/architecture.md, Layers: a module imports its own layer or a lower one, never a higher one
    (lazy imports inside functions count too)."""
    bad = []
    for name, _, tree in _modules():
        own = RANK.get(_unit(name), 0)
        for target, _, line in _imports(tree):
            if RANK.get(_unit(target), 0) > own and (name, target) not in UPWARD_ALLOWED:
                bad.append(f"{name}:{line} imports {target}")
    assert not bad, "\n".join(bad)


def test_analysis_packages_form_a_dag():
    edges: dict[str, set[str]] = defaultdict(set)
    for name, _, tree in _modules():
        u = _unit(name)
        if u in ANALYSES:
            edges[u] |= {_unit(t) for t, _, _ in _imports(tree)} & ANALYSES - {u}
    state: dict[str, int] = {}

    def visit(u: str, path: list[str]) -> None:
        if state.get(u) == 1:
            pytest.fail("import cycle between analyses: " + " → ".join(path + [u]))
        if state.get(u) == 2:
            return
        state[u] = 1
        for v in sorted(edges[u]):
            visit(v, path + [u])
        state[u] = 2

    for u in sorted(ANALYSES):
        visit(u, [])


def test_no_private_name_imported_across_modules():
    """A name with a leading underscore is private to its module; what is shared is promoted."""
    bad = [f"{name}:{line} imports {n} from {target}"
           for name, _, tree in _modules() for target, names, line in _imports(tree)
           for n in names if n.startswith("_") and not n.startswith("__") and target != name]
    assert not bad, "\n".join(bad)


def test_private_modules_stay_in_their_package():
    """A module named ``_x`` (e.g. ``stress/_kernels.py``) serves its own package only."""
    bad = []
    for name, _, tree in _modules():
        for target, _, line in _imports(tree):
            parts = target.split(".")
            private = [k for k, p in enumerate(parts) if p.startswith("_") and not p.startswith("__")]
            if private and not name.startswith(".".join(parts[: private[0]]) + "."):
                bad.append(f"{name}:{line} imports {target}")
    assert not bad, "\n".join(bad)


def test_modules_stay_readable():
    long = [f"{p.relative_to(SRC)}: {n} lines"
            for _, p, _ in _modules() if p.name not in DATA_MODULES
            and (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_MODULE_LINES]
    assert not long, f"modules above {MAX_MODULE_LINES} lines:\n" + "\n".join(long)


def test_functions_stay_readable():
    long = []
    for _, p, tree in _modules():
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                n = node.end_lineno - node.lineno + 1
                if n > MAX_FUNCTION_LINES:
                    long.append(f"{p.relative_to(SRC)}:{node.lineno} {node.name}: {n} lines")
    assert not long, f"functions above {MAX_FUNCTION_LINES} lines:\n" + "\n".join(long)
