"""The import structure of sph/, validation/ and reports/, read statically with `ast` (imports inside
functions and `try` blocks count): no module imports itself back through a chain of others, and the
solver (sph/) knows nothing of the suite: only the command-line dispatcher sph/cli.py imports
`validation` or `reports`. And pyproject declares what they and tools/ import, nothing more.
"""
import ast
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("sph", "validation", "reports")
DISPATCHER = "sph.cli"


def project_modules():
    """{dotted module name: path} of every .py file under the three packages."""
    mods = {}
    for pkg in PACKAGES:
        for p in sorted((REPO / pkg).rglob("*.py")):
            parts = list(p.relative_to(REPO).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            mods[".".join(parts)] = p
    return mods


def _is_package(path):
    return path.name == "__init__.py"


def imports_of(name, path, mods):
    """The project modules that module `name` imports: `from A import b` counts as A.b when that is a
    module, else as A; relative imports are resolved against the module's package."""
    pkg = name if _is_package(path) else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")
                base = base[: len(base) - (node.level - 1)]
                src = ".".join(base + ([node.module] if node.module else []))
            else:
                src = node.module
            targets = [f"{src}.{a.name}" if f"{src}.{a.name}" in mods else src for a in node.names]
        else:
            continue
        for t in targets:
            while t and t not in mods:  # `import a.b.c` of a name inside a module: the module
                t = t.rpartition(".")[0]
            if t and t != name:
                out.add(t)
    return out


def import_graph():
    mods = project_modules()
    return {name: imports_of(name, path, mods) for name, path in mods.items()}


def find_cycle(graph):
    """One import cycle as [m0, m1, ..., m0], or None (depth-first search, colours white/grey/black)."""
    state, stack = {}, []

    def visit(m):
        state[m] = "grey"
        stack.append(m)
        for n in sorted(graph.get(m, ())):
            if state.get(n) == "grey":
                return stack[stack.index(n):] + [n]
            if n not in state:
                c = visit(n)
                if c:
                    return c
        stack.pop()
        state[m] = "black"
        return None

    for m in sorted(graph):
        if m not in state:
            c = visit(m)
            if c:
                return c
    return None


def test_the_walk_sees_every_package_and_imports_inside_functions():
    g = import_graph()
    assert {m.split(".")[0] for m in g} == set(PACKAGES)
    # sph/cli.py imports the suite only inside its sub-command functions: the walk must see those
    assert any(t.startswith(("validation", "reports")) for t in g[DISPATCHER]), sorted(g[DISPATCHER])


def test_find_cycle_reports_a_cycle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": set()}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


def test_no_import_cycle():
    cycle = find_cycle(import_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_solver_does_not_import_the_suite():
    bad = sorted(f"{m} imports {t}" for m, ts in import_graph().items() if m.split(".")[0] == "sph"
                 and m != DISPATCHER for t in ts if t.split(".")[0] in ("validation", "reports"))
    assert not bad, "; ".join(bad)


# pyproject's distributions whose import name differs, and the imports that come with a declared one
IMPORT_NAME = {"scikit-image": "skimage", "dask": "distributed"}
NOT_IMPORTED = {"tbb": "Numba's threading layer, loaded by numba"}
COMES_WITH = {"llvmlite": "numba", "vtk": "pyvista", "vtkmodules": "pyvista",
              "pysplashsurf": "optional: sph/surface/bench.py compares with it when installed"}


def third_party_imports():
    """{top-level module: [files]} imported by sph/, validation/, reports/ and tools/ outside the stdlib."""
    import sys
    out = {}
    for folder in PACKAGES + ("tools",):
        for p in sorted((REPO / folder).rglob("*.py")):
            for node in ast.walk(ast.parse(p.read_text(), str(p))):
                names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                         [node.module] if isinstance(node, ast.ImportFrom) and not node.level else [])
                for n in names:
                    top = n.split(".")[0]
                    if top not in sys.stdlib_module_names and top not in PACKAGES + ("tools",):
                        out.setdefault(top, []).append(str(p.relative_to(REPO)))
    return out


def test_declared_dependencies_are_the_imported_ones():
    """`make setup` installs pyproject's dependencies and dev extras: each runtime dependency is imported
    by the code (none installed for nothing), and every third-party import is declared."""
    import re
    import tomllib
    proj = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]

    def import_names(reqs):
        dists = [re.match(r"[A-Za-z0-9_.-]+", r).group(0).lower() for r in reqs]
        return {IMPORT_NAME.get(d, d.replace("-", "_")) for d in dists}

    runtime = import_names(proj["dependencies"])
    declared = runtime | import_names(proj["optional-dependencies"]["dev"])
    used = third_party_imports()
    unused = sorted(runtime - set(used) - set(NOT_IMPORTED))
    assert not unused, f"declared in pyproject's dependencies, imported nowhere: {unused}"
    undeclared = sorted(f"{m} ({used[m][0]})" for m in used if m not in declared | set(COMES_WITH))
    assert not undeclared, f"imported, not in pyproject: {undeclared}"
