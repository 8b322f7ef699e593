"""The layering of design.md section 1, kept true by walking every import with ast.

lander (the application) -> all;   crosscheck -> guidance, indirect, ocp;
guidance -> ocp;   indirect -> ocp;   ocp -> (none)
guidance and indirect never import each other; cvxpy/clarabel only in guidance.convex;
inside guidance.convex, lcvx and scp never import each other, closed_loop builds on lcvx, and
all three share guidance.convex._clarabel only; examples use public names only (no ``_private``
modules or names). The import graph has no cycle, function-local imports counted as edges, and
a function-local import of our own modules is a deliberately lazy heavy dependency with a
``# lazy:`` comment saying why (issue 22).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
OURS = {"ocp", "guidance", "indirect", "crosscheck", "lander"}
ALLOWED = {
    "ocp": {"ocp"},
    "guidance": {"guidance", "ocp"},
    "indirect": {"indirect", "ocp"},
    "crosscheck": {"crosscheck", "guidance", "indirect", "ocp"},
    "lander": OURS,
}


def _imports(path: Path):
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, node.lineno
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module, node.lineno
            for alias in node.names:
                yield f"{node.module}.{alias.name}", node.lineno


def _files(package: str):
    return sorted((ROOT / package).rglob("*.py"))


def _violations(package: str, path: Path, where: str) -> list[str]:
    """The imports of module ``path`` (in ``package``, inside ``where``) the layering forbids."""
    bad = []
    for name, line in _imports(path):
        top = name.split(".")[0]
        if top in OURS and top not in ALLOWED[package]:
            bad.append(f"{where}:{line} imports {name}")
        if top in {"cvxpy", "clarabel"} and not where.startswith("guidance/convex/"):
            bad.append(f"{where}:{line} imports {name}")
    return bad


@pytest.mark.parametrize("package", sorted(ALLOWED))
def test_layering(package):
    bad = []
    for path in _files(package):
        bad += _violations(package, path, str(path.relative_to(ROOT)))
    assert not bad, "layering violated:\n" + "\n".join(bad)


# guidance.convex's subpackages -> what each may import of guidance.convex (besides itself)
CONVEX = {"lcvx": {"_clarabel"}, "scp": {"_clarabel"}, "closed_loop": {"_clarabel", "lcvx"}}


@pytest.mark.parametrize("sub", sorted(CONVEX))
def test_convex_subpackages_are_layered(sub):
    """LCVX and SCP are independent solvers; the closed loop re-plans with LCVX. None imports
    the ``guidance.convex`` facade (which would reach every other one)."""
    bad = []
    for path in _files(f"guidance/convex/{sub}"):
        for name, line in _imports(path):
            parts = name.split(".")
            if parts[:2] != ["guidance", "convex"]:
                continue
            if len(parts) == 2 or parts[2] not in CONVEX[sub] | {sub}:
                bad.append(f"{path.relative_to(ROOT)}:{line} imports {name}")
    assert not bad, "guidance.convex layering violated:\n" + "\n".join(bad)


@pytest.mark.parametrize("package", ["ocp", "guidance", "indirect", "crosscheck"])
def test_the_application_is_imported_by_no_library_package(package, tmp_path):
    """The checker itself: a library module importing `lander`, in any of the three import
    forms, is reported (so `test_layering` passing means no such import exists)."""
    module = tmp_path / "bad.py"
    module.write_text(
        "import lander\n"
        "from lander.runner import crosscheck_problem\n"
        "def f():\n"
        "    from lander import catalogue\n"
    )
    found = _violations(package, module, f"{package}/bad.py")
    assert found == [
        f"{package}/bad.py:1 imports lander",
        f"{package}/bad.py:2 imports lander.runner",
        f"{package}/bad.py:2 imports lander.runner.crosscheck_problem",
        f"{package}/bad.py:4 imports lander",
        f"{package}/bad.py:4 imports lander.catalogue",
    ]
    # and the application may import it all
    assert _violations("lander", module, "lander/bad.py") == []


def test_ocp_depends_on_numpy_and_casadi_only():
    third_party = set()
    for path in _files("ocp"):
        for name, _ in _imports(path):
            top = name.split(".")[0]
            if top not in OURS and top not in _stdlib():
                third_party.add(top)
    assert third_party <= {"numpy", "casadi"}, third_party


def test_examples_use_public_names_only():
    bad = []
    for path in sorted((ROOT / "examples").glob("*.py")):
        for name, line in _imports(path):
            if name.split(".")[0] in OURS and any(p.startswith("_") for p in name.split(".")):
                bad.append(f"{path.name}:{line} imports {name}")
    assert not bad, bad


def _stdlib():
    import sys

    return set(sys.stdlib_module_names) | {"__future__"}


def test_every_source_folder_is_a_package():
    """A folder of modules without __init__.py is not installed by `pip install .`."""
    missing = [
        str(d.relative_to(ROOT))
        for pkg in sorted(OURS)
        for d in [ROOT / pkg, *(p for p in (ROOT / pkg).rglob("*") if p.is_dir())]
        if d.name != "__pycache__" and list(d.glob("*.py")) and not (d / "__init__.py").exists()
    ]
    assert not missing, missing


def test_campaigns_are_the_top_layer():
    """lander.campaign may import every package; only its CLI command imports it, and the
    execution/table stack (dask, distributed, pandas, pyarrow, tqdm) stays inside it."""
    stack = {"dask", "distributed", "pandas", "pyarrow", "tqdm"}
    campaign = ROOT / "lander/campaign"
    cli = ROOT / "lander/cli/campaign.py"
    bad = []
    for package in sorted(ALLOWED):
        for path in _files(package):
            if path.is_relative_to(campaign):
                continue
            for name, line in _imports(path):
                if name.startswith("lander.campaign") and path != cli:
                    bad.append(f"{path.relative_to(ROOT)}:{line} imports {name}")
                if name.split(".")[0] in stack:
                    bad.append(f"{path.relative_to(ROOT)}:{line} imports {name}")
    assert not bad, "campaign layering violated:\n" + "\n".join(bad)


@pytest.mark.parametrize("package", ["crosscheck", "lander"])
def test_type_checking_imports_match_the_lazy_exports(package):
    """The `if TYPE_CHECKING:` imports a type checker reads are the lazy `_EXPORTS`, exactly."""
    import importlib

    exports = importlib.import_module(package)._EXPORTS
    tree = ast.parse((ROOT / package / "__init__.py").read_text())
    block = next(n for n in tree.body if isinstance(n, ast.If) and ast.unparse(n.test) ==
                 "TYPE_CHECKING")  # fmt: skip
    imported = {a.name: node.module for node in block.body if isinstance(node, ast.ImportFrom)
                for a in node.names}  # fmt: skip
    assert imported == exports


def _method_names() -> set[str]:
    from crosscheck.registry import METHODS

    return set(METHODS.names())


def _dispatch_tables(path: Path, where: str, names: set[str]) -> list[str]:
    """Dict literals in ``path`` keyed by two or more method names."""
    bad = []
    for node in ast.walk(ast.parse(path.read_text(), filename=where)):
        if isinstance(node, ast.Dict):
            keys = {k.value for k in node.keys if isinstance(k, ast.Constant)}
            if len(keys & names) >= 2:
                bad.append(f"{where}:{node.lineno} keys {sorted(keys & names)}")
    return bad


def test_no_string_dispatch_table_outside_the_registry():
    """Methods are found through `crosscheck.registry.METHODS`: no module of the library keeps
    its own table keyed by method names (the old DIRECT_METHODS, SCP_METHODS, SOLVERS and
    BYTES_PER_INTERVAL). The registry's own index of where the built-ins live is the one."""
    names = _method_names()
    bad = []
    for package in sorted(OURS):
        for path in _files(package):
            where = str(path.relative_to(ROOT))
            if where != "crosscheck/registry.py":
                bad += _dispatch_tables(path, where, names)
    assert not bad, "method-name tables outside the registry:\n" + "\n".join(bad)


def test_the_dispatch_check_can_fail(tmp_path):
    old = tmp_path / "old.py"  # the table crosscheck/pipeline.py had
    old.write_text('M = {"hermite-simpson": lambda n: n, "radau": lambda n: n}\n')
    assert _dispatch_tables(old, "old.py", _method_names()) == [
        "old.py:1 keys ['hermite-simpson', 'radau']"
    ]


# --- the import graph (issue 22): no circles, and function-local imports only when lazy ---


def _module_files(root: Path = ROOT) -> dict[str, Path]:
    """``{dotted module name: path}`` for every module of the five packages under ``root``."""
    modules = {}
    for package in sorted(OURS):
        for path in sorted((root / package).rglob("*.py")):
            name = ".".join(path.relative_to(root).with_suffix("").parts)
            modules[name.removesuffix(".__init__")] = path
    return modules


def _lazy_exports(path: Path) -> dict[str, str]:
    """A package ``__init__``'s ``_EXPORTS`` table (``{name: module}``), or ``{}``."""
    for node in ast.parse(path.read_text()).body:
        if (isinstance(node, ast.Assign) and len(node.targets) == 1
                and ast.unparse(node.targets[0]) == "_EXPORTS"):  # fmt: skip
            return ast.literal_eval(node.value)
    return {}


def _is_type_checking(node: ast.AST) -> bool:
    return isinstance(node, ast.If) and ast.unparse(node.test) in {
        "TYPE_CHECKING",
        "typing.TYPE_CHECKING",
    }


def _import_nodes(tree: ast.AST, local: bool = False):
    """``(node, local)`` for every import statement, ``local`` when inside a function body;
    ``if TYPE_CHECKING:`` blocks are skipped (a type checker's imports run nothing)."""
    for child in ast.iter_child_nodes(tree):
        if _is_type_checking(child):
            continue
        if isinstance(child, ast.Import | ast.ImportFrom):
            yield child, local
        inside = local or isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda)
        yield from _import_nodes(child, inside)


def _targets(node: ast.Import | ast.ImportFrom, modules: dict[str, Path], exports) -> set[str]:
    """Our modules that executing the import statement ``node`` runs, as named: the module
    itself, a submodule imported by name, or the module a lazy ``_EXPORTS`` table names."""
    if isinstance(node, ast.Import):
        return {a.name for a in node.names if a.name in modules}
    if node.level or not node.module or node.module not in modules:
        return set()
    found = set()
    for alias in node.names:
        sub = f"{node.module}.{alias.name}"
        lazy = exports(node.module).get(alias.name)
        if sub in modules:
            found.add(sub)
        elif lazy is not None:
            found.add(lazy)  # the lazy __init__ imports it on this access
        else:
            found.add(node.module)  # a name the module (or an eager __init__) defines
    return found


def _import_graph(root: Path = ROOT):
    """``(graph, local)``: ``graph[m]`` the modules importing ``m`` runs first (at module level
    or inside a function), ``local[m]`` the ``(line, target, node)`` of its function-local
    imports of our modules.

    Importing ``a.b.c`` also runs the ``__init__`` of ``a`` and ``a.b``: an edge to each
    ancestor package unless the importer is inside it (a package's own modules run after its
    ``__init__`` started). A lazy ``__init__``'s ``_EXPORTS`` strings are not edges: only a
    name's access imports its module, and that access is the importer's edge.
    """
    modules = _module_files(root)
    tables: dict[str, dict[str, str]] = {}

    def exports(package: str) -> dict[str, str]:
        if package not in tables:
            path = modules[package]
            tables[package] = _lazy_exports(path) if path.name == "__init__.py" else {}
        return tables[package]

    graph: dict[str, set[str]] = {m: set() for m in modules}
    local: dict[str, list] = {m: [] for m in modules}
    for name, path in modules.items():
        tree = ast.parse(path.read_text(), filename=str(path))
        for node, in_function in _import_nodes(tree):
            targets = _targets(node, modules, exports) - {name}
            for target in sorted(targets):
                parts = target.split(".")
                for i in range(1, len(parts)):
                    ancestor = ".".join(parts[:i])
                    if not (name == ancestor or name.startswith(ancestor + ".")):
                        graph[name].add(ancestor)
                graph[name].add(target)
                if in_function:
                    local[name].append((node.lineno, target, node))
    return graph, local, modules


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every strongly connected component of two or more modules, or with a self-edge."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found = []
    for start in sorted(graph):
        if start in index:
            continue
        # iterative Tarjan: (node, iterator over its successors)
        work = [(start, iter(sorted(graph[start])))]
        index[start] = low[start] = len(index)
        stack.append(start)
        on_stack.add(start)
        while work:
            v, successors = work[-1]
            for w in successors:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                    break
                if w in on_stack:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    component = []
                    while True:
                        w = stack.pop()
                        on_stack.discard(w)
                        component.append(w)
                        if w == v:
                            break
                    if len(component) > 1 or v in graph[v]:
                        found.append(sorted(component))
    return found


def _a_cycle(graph: dict[str, set[str]], component: list[str]) -> list[str]:
    """One closed path through ``component`` (first module repeated last), to report."""
    members = set(component)
    start = component[0]
    paths = {start: [start]}
    frontier = [start]
    while frontier:
        nxt = []
        for v in frontier:
            for w in sorted(graph[v] & members):
                if w == start:
                    return paths[v] + [start]
                if w not in paths:
                    paths[w] = paths[v] + [w]
                    nxt.append(w)
        frontier = nxt
    return component


def _unexplained_lazy_imports(local, modules, root: Path = ROOT) -> list[str]:
    """Function-local imports of our modules without a ``# lazy:`` comment saying why: on the
    import's own lines, or on the line directly above it or above the block of import
    statements it ends (one comment for two imports kept lazy for the same reason)."""
    bad = []
    for name, imports in local.items():
        path = modules[name]
        lines = path.read_text().splitlines()
        statements = [n for n, _ in _import_nodes(ast.parse(path.read_text()))]
        ending = {n.end_lineno: n for n in statements}
        for line, target, node in imports:
            own = lines[node.lineno - 1 : node.end_lineno]
            first = node
            while first.lineno - 1 in ending:  # the import statement directly above
                first = ending[first.lineno - 1]
            above = lines[first.lineno - 2].strip() if first.lineno >= 2 else ""
            if not any("# lazy:" in text for text in own) and not above.startswith("# lazy:"):
                bad.append(f"{path.relative_to(root)}:{line} imports {target} inside a function")
    return sorted(set(bad))


def test_the_import_graph_has_no_cycle():
    """Counting function-local imports as edges too: a cycle hidden inside a function is still
    a cycle (the modules cannot be understood, or imported, one before the other)."""
    graph, _, _ = _import_graph()
    cycles = [" -> ".join(_a_cycle(graph, c)) for c in _cycles(graph)]
    assert not cycles, "import cycles:\n" + "\n".join(cycles)


def test_every_function_local_import_says_why_it_is_lazy():
    """A function-local import of our own modules is a deliberately lazy heavy dependency
    (CVXPY, SciPy, matplotlib, Dask, the solvers), kept off a light path, with a ``# lazy:``
    comment saying which and why; any other import belongs at the top of the module."""
    _, local, modules = _import_graph()
    bad = _unexplained_lazy_imports(local, modules)
    assert not bad, "function-local imports without a `# lazy:` reason:\n" + "\n".join(bad)


def _write_package(root: Path, files: dict[str, str]) -> None:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)


def test_the_cycle_check_can_fail(tmp_path):
    """A cycle closed by a function-local import is found and reported by its modules; one
    closed only inside ``if TYPE_CHECKING:`` or through a lazy ``_EXPORTS`` string is not."""
    _write_package(tmp_path, {
        "ocp/__init__.py": '_EXPORTS = {"g": "ocp.b"}\n',
        "ocp/a.py": "from ocp.b import g\n",
        "ocp/b.py": "def g():\n    from ocp.a import x  # lazy: hides the cycle\n",
        "ocp/c.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import ocp.d\n",
        "ocp/d.py": "import ocp.c\n",
        "ocp/e.py": "from ocp import g\n",  # -> ocp.b, the module the table names
        "lander/__init__.py": "",
        "lander/f.py": "from ocp import g\n",  # and, from outside, ocp's __init__
    })  # fmt: skip
    graph, local, modules = _import_graph(tmp_path)
    assert graph["ocp.e"] == {"ocp.b"}
    assert graph["lander.f"] == {"ocp", "ocp.b"}
    assert graph["ocp"] == set()  # the table's strings are no edges
    assert _cycles(graph) == [["ocp.a", "ocp.b"]]
    assert _a_cycle(graph, ["ocp.a", "ocp.b"]) == ["ocp.a", "ocp.b", "ocp.a"]
    assert _unexplained_lazy_imports(local, modules, tmp_path) == []


def test_the_lazy_comment_check_can_fail(tmp_path):
    _write_package(tmp_path, {
        "lander/__init__.py": "",
        "lander/light.py": "X = 1\n",
        "lander/cli.py": (
            "def run():\n"
            "    from lander.light import X\n"  # no reason
            "    # lazy: matplotlib, only for figures\n"
            "    from lander.light import X\n"
            "    import lander.light\n"  # the same block: the comment above covers it
            "\n"
            "    import lander.light  # lazy: as above\n"
            "    # a comment that is no reason\n"
            "    import lander.light\n"
        ),
    })  # fmt: skip
    graph, local, modules = _import_graph(tmp_path)
    assert _cycles(graph) == []
    assert _unexplained_lazy_imports(local, modules, tmp_path) == [
        "lander/cli.py:2 imports lander.light inside a function",
        "lander/cli.py:9 imports lander.light inside a function",
    ]
