"""The package's layers, as an import contract checked through indirect imports (issue 42 item 4).

    core/         paths, io, settled, device, progress, settings, params,  import no other layer
                  names, deps, checkpoint, shipped
    science       world/ <- reconstruction/ <- planning/                 core and the science before
    reporting/    text, files, plots, figures, summary, ...              core and the science
    pipeline/     jobs, pool, queue, status, verify, kernel, notebook,   anything
                  html, runtime, dvc_plots

Each layer is a folder of the package (issue 42 item 4), so a module's layer is the first name of its path.

Every import counts, at module level or inside a function (a worker's entry point still runs it). The edges that
break the contract today are listed in KNOWN, each with the change that removes it; the test fails when a new one
appears and when a listed one is gone (then delete its line)."""
import ast
from pathlib import Path

ROOT = Path(__file__).parent.parent
PKG = ROOT / "laeutils"

FOUNDATIONS = {"core"}
SCIENCE = ("world", "reconstruction", "planning")  # each may import the ones before it
PIPELINE = {"pipeline"}
REPORTING = {"reporting"}

# (importer, imported): what breaks the contract on main, and what would mend it. Mended: io -> reporting (the
# table and figure writers moved to reporting/files.py), shipped -> reconstruction (laeutils/core/checkpoint.py).
KNOWN: dict[tuple[str, str], str] = {}


def _module_of(path: Path) -> str:
    return ".".join(path.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")


def _direct_imports(path: Path) -> set[str]:
    """The laeutils modules `path` imports anywhere in its body (`from laeutils.x import y` counts y when it is a
    module of its own)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("laeutils")}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and (node.module or "").startswith("laeutils"):
            out.add(node.module)
            out |= {f"{node.module}.{a.name}" for a in node.names if _file(f"{node.module}.{a.name}")}
    return {m for m in out if _file(m)}


def _file(module: str) -> Path | None:
    base = ROOT.joinpath(*module.split("."))
    return next((p for p in (base.with_suffix(".py"), base / "__init__.py") if p.is_file()), None)


MODULES = {_module_of(p): p for p in sorted(PKG.rglob("*.py"))}
GRAPH = {m: _direct_imports(p) for m, p in MODULES.items()}


def _reach(module: str, graph: dict) -> set[str]:
    seen, todo = set(), [module]
    while todo:
        for nxt in graph.get(todo.pop(), ()):
            if nxt not in seen:
                seen.add(nxt)
                todo.append(nxt)
    return seen - {module}


def _unit(module: str) -> str:
    """The layer unit of a module: its top-level name under laeutils (a subpackage or a top-level module)."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def _allowed(src: str, dst: str) -> bool:
    if src == dst or dst == "":
        return True
    if src in FOUNDATIONS:
        return dst in FOUNDATIONS
    if src in SCIENCE:
        return dst in FOUNDATIONS or dst in SCIENCE[: SCIENCE.index(src)]
    if src in REPORTING:
        return dst in FOUNDATIONS | set(SCIENCE) | REPORTING
    return True  # the pipeline tools orchestrate everything below them


def _edges(graph: dict) -> dict[tuple[str, str], list[str]]:
    """(importer unit, imported unit) -> the modules behind each forbidden edge, reached directly or indirectly."""
    bad = {}
    for module in MODULES:
        for reached in _reach(module, graph):
            if not _allowed(_unit(module), _unit(reached)):
                bad.setdefault((_unit(module), _unit(reached)), []).append(f"{module} -> {reached}")
    return bad


def _without_known(graph: dict) -> dict:
    """The import graph with the direct imports behind KNOWN's edges cut."""
    return {a: {b for b in bs if (_unit(a), _unit(b)) not in KNOWN} for a, bs in graph.items()}


def test_every_module_is_in_a_layer():
    layered = FOUNDATIONS | set(SCIENCE) | PIPELINE | REPORTING
    assert {_unit(m) for m in MODULES} - {""} <= layered, {_unit(m) for m in MODULES} - {""} - layered
    assert not [p.name for p in PKG.glob("*.py") if p.name != "__init__.py"], "a module outside the layers' folders"


def test_the_import_graph_is_read():
    assert "laeutils.reconstruction.recmae" in GRAPH["laeutils.planning.rewards"] | _reach(
        "laeutils.planning.rewards", GRAPH)
    assert "laeutils.core.io" in GRAPH["laeutils.planning.env"]


def test_no_import_breaks_the_layers_directly_or_indirectly_beyond_the_known_edges():
    """E.g. a science module that imports `io` reaches whatever `io` imports: with KNOWN's edges cut, nothing
    forbidden is reached."""
    bad = _edges(_without_known(GRAPH))
    assert not bad, {e: chains[:3] for e, chains in bad.items()}


def test_each_known_edge_still_exists():
    """A mended edge is deleted from KNOWN, so that it cannot come back unnoticed."""
    edges = {(_unit(a), _unit(b)) for a, bs in GRAPH.items() for b in bs}
    assert set(KNOWN) <= edges, f"{set(KNOWN) - edges} no longer break the layers: delete them from KNOWN"
