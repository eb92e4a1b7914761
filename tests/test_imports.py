"""Two import rules of the package (issue 42 item 4; its layers: tests/test_layers.py): no private name crosses
a module, and a function-level import is a pool worker's job runner (planning/jobs.py) or one of the few that
must stay lazy, each with its reason."""
import ast

from laeutils.core.paths import project_root

ROOT = project_root()
PKG = ROOT / "laeutils"


def _trees():
    return {str(p.relative_to(ROOT)): ast.parse(p.read_text()) for p in PKG.rglob("*.py")}


def test_no_private_name_crosses_a_module():
    crossing = []
    for path, tree in _trees().items():
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                crossing += [(path, f"{node.module}.{a.name}") for a in node.names
                             if a.name.startswith("_") and not a.name.startswith("__")]
            elif (isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__")
                  and isinstance(node.value, ast.Name) and node.value.id not in ("self", "cls")):
                crossing.append((path, f"{node.value.id}.{node.attr}"))
    assert not crossing, crossing


# (file, function) -> why its import stays inside the function
LAZY = {
    ("laeutils/pipeline/runtime.py", "configure"): "torch: after the thread count is set, before torch starts its pools",
    ("laeutils/pipeline/runtime.py", "setup"): "device and plots bring torch and matplotlib: after configure",
    ("laeutils/pipeline/pool.py", "_one"): "a spawned worker: runtime after the thread environment is set",
    ("laeutils/pipeline/pool.py", "_executor"): "distributed: only with --scheduler",
    ("laeutils/pipeline/pool.py", "_as_dask_worker"): "distributed: only on a Dask worker",
    ("laeutils/core/progress.py", "bar"): "tqdm's notebook or terminal bar, chosen at the call",
    ("laeutils/pipeline/notebook.py", "clean"): "nbformat: only when a notebook is written",
    ("laeutils/pipeline/notebook.py", "main"): "papermill's command line: the stage entry point",
    ("laeutils/pipeline/html.py", "mathjax_source"): "jupyter_server_mathjax: only for make html",
    ("laeutils/pipeline/html.py", "convert"): "nbconvert: only for make html",
    ("laeutils/reporting/plots.py", "show_compact"): "IPython: only inside a notebook",
    ("laeutils/reporting/show.py", "show_markdown"): "IPython: only inside a notebook",
    ("laeutils/planning/env.py", "__init__"): "gymnasium: its spaces only when the environment is built",
    ("laeutils/reconstruction/kriging.py", "_solve"): "pykrige: only for the cross-check",
    ("laeutils/pipeline/queue.py", "ablation_runs"): "the planning stack (torch) only when the ablation's runs are queued",
}


def test_function_level_imports_are_the_lazy_ones_or_worker_entry_points():
    found = set()
    for path, tree in _trees().items():
        for fn in ast.walk(tree):
            if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                if any(isinstance(n, (ast.Import, ast.ImportFrom)) for n in ast.walk(fn)):
                    found.add((path, fn.name))
    jobs = {f for f in found if f[0] == "laeutils/pipeline/jobs.py"}  # each job runs in a pool worker
    assert found - jobs == set(LAZY), f"new: {sorted(found - jobs - set(LAZY))}; gone: {sorted(set(LAZY) - found)}"
