"""The DVC pipeline tells the truth: every stage depends on exactly the code its notebook runs, and
committed files carry no paths of the machine they were made on."""
import ast
import re
from pathlib import Path

import pytest
import yaml

from laeutils.core.deps import closure, notebook_sources
from laeutils.core.paths import project_root
from laeutils.pipeline.status import STUDIES  # the stages `make studies` runs

ROOT = project_root(Path(__file__).parent)
DVC = yaml.safe_load((ROOT / "dvc.yaml").read_text())


def _expand(stages: dict) -> dict:
    """foreach stages as one instance with the key `KEY` (their `do` block), the others as they are."""
    out = {}
    for name, s in stages.items():
        if "foreach" in s:
            out[f"{name}@KEY"] = yaml.safe_load(yaml.safe_dump(s["do"]).replace("${key}", "KEY"))
        else:
            out[name] = s
    return out


STAGES = _expand(DVC["stages"])


def _notebook(stage: dict) -> Path | None:
    nbs = [d for d in stage["deps"] if d.startswith("notebooks/") and d.endswith(".ipynb")]
    return ROOT / nbs[0] if nbs else None


def _code_deps(stage: dict) -> set[str]:
    return {d for d in stage["deps"] if d.startswith("laeutils")}


def _covered(module: str, deps: set[str]) -> bool:
    return module in deps or any(module.startswith(d.rstrip("/") + "/") for d in deps)


def test_every_notebook_has_a_stage_that_runs_it():
    notebooks = sorted(p.relative_to(ROOT).as_posix() for p in (ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb"))
    run = sorted(str(_notebook(s).relative_to(ROOT)) for s in STAGES.values() if _notebook(s))
    assert run == notebooks
    for name, s in STAGES.items():
        nb = _notebook(s)
        if nb:
            out = f"results/notebooks/{nb.stem}/KEY.ipynb" if name.endswith("@KEY") else f"results/notebooks/{nb.name}"
            assert f"notebooks/{nb.name} {out}" in s["cmd"], name


@pytest.mark.parametrize("name", sorted(STAGES))
def test_stage_depends_on_every_module_its_notebook_imports(name):
    stage = STAGES[name]
    nb = _notebook(stage)
    if nb is not None:  # the notebook's code, and what runs it (laeutils.pipeline.notebook: papermill, then the clean copy)
        sources = notebook_sources(nb) + ["import laeutils.pipeline.notebook"]
    else:  # a python -m stage
        module = re.search(r"python -m (\S+)", stage["cmd"]).group(1)
        sources = [f"import {module}"]
    needed = closure(sources, ROOT)
    deps = _code_deps(stage)
    missing = [m for m in needed if not _covered(m, deps)]
    assert not missing, f"stage {name} runs {missing} but does not depend on them"
    extra = sorted(d for d in deps if not any(m == d or m.startswith(d.rstrip("/") + "/") for m in needed))
    assert not extra, f"stage {name} depends on {extra}, which its notebook never imports (deps must stay tight)"


def test_the_closure_follows_imports_inside_modules(tmp_path):
    pkg = tmp_path / "laeutils"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "a.py").write_text("def f():\n    from laeutils.sub import b\n")
    (pkg / "sub" / "b.py").write_text("import laeutils.c\n")
    (pkg / "c.py").write_text("")
    (pkg / "unused.py").write_text("")
    got = closure(["from laeutils import a"], tmp_path)
    assert got == ["laeutils/__init__.py", "laeutils/a.py", "laeutils/c.py", "laeutils/sub/__init__.py",
                   "laeutils/sub/b.py"]


def test_every_planner_run_is_a_stage_and_every_stage_a_run():
    from laeutils.core import params as P

    foreach = DVC["stages"]["train_planner"]["foreach"]
    assert foreach == "${planner_runs}"
    for profile in P.PROFILES:
        runs = P.resolve_profile(profile)["planner_runs"]
        assert all(r["planner"] in P.PLANNERS for r in runs.values())


def test_planning_code_does_not_rerun_the_reconstruction_stages():
    for name in ("channel_model", "dataset", "recmae", "baselines"):
        assert not any(d.startswith("laeutils/planning") for d in _code_deps(STAGES[name])), name


def test_every_stage_records_its_wall_time():
    for name, s in STAGES.items():
        nb = _notebook(s)
        if nb:
            outs = [next(iter(o)) if isinstance(o, dict) else o for o in s["outs"]]
            stem = "07_planner_KEY" if name.endswith("@KEY") else nb.stem
            folder = "results/studies/timings" if name in STUDIES else "results/timings"
            assert f"{folder}/{stem}.json" in outs, name




def _paths(entries) -> list[str]:
    return [next(iter(e)) if isinstance(e, dict) else e for e in entries or []]


def test_no_main_stage_reads_what_a_study_writes():
    """`make repro` is `dvc repro summary`: the studies stay out of it only while no other stage's dependency
    (a file, or a folder such as results/metrics) holds one of their outputs. DVC links a dependency to every
    stage whose output lies inside it."""
    written = [o for name in STUDIES for o in _paths(STAGES[name]["outs"]) + _paths(STAGES[name].get("metrics"))]
    assert all(o.startswith(("data/", "results/studies/", "results/notebooks/", "results/tables/", "results/figures/"))
               for o in written)
    for name, s in STAGES.items():
        if name in STUDIES:
            continue
        for d in _paths(s.get("deps")):
            hit = [o for o in written if o == d or o.startswith(d.rstrip("/") + "/")]
            assert not hit, f"stage {name} depends on {d}, which holds the studies' {hit}"


# an absolute path of some machine: /home/..., /root/..., /tmp/..., /work/..., /Users/..., C:\...
ABSOLUTE = re.compile(r"(?<![\w.~-])(/(home|root|tmp|work|Users|private|var/folders|opt|mnt|srv)/[\w.-]+|[A-Z]:\\\\[\w])")


@pytest.mark.parametrize("folder", ["results", "notebooks", "docs"])
def test_committed_files_carry_no_machine_paths(folder):
    bad = []
    for p in sorted((ROOT / folder).rglob("*")):
        if p.is_file() and p.suffix in (".ipynb", ".md", ".csv", ".json", ".tex", ".yaml", ".txt"):
            for m in ABSOLUTE.finditer(p.read_text(errors="replace")):
                bad.append(f"{p.relative_to(ROOT)}: {m.group(0)}")
    assert not bad, "absolute machine paths in committed files:\n" + "\n".join(bad[:20])


def test_the_path_scan_catches_what_it_should():
    assert ABSOLUTE.search("PosixPath('/work/main/results/figures/x.png')")
    assert ABSOLUTE.search("/root/.venv/lib/python3.11/site-packages/tqdm/auto.py:21: TqdmWarning")
    assert not ABSOLUTE.search("results/figures/x.png and https://example.org/tmp/x and 10/5/3 %")


def test_the_summary_stage_depends_on_the_modules_it_runs():
    stage = DVC["stages"]["summary"]
    module = stage["cmd"].split("python -m ")[1].split()[0]
    assert _code_deps(stage) == set(closure([f"import {module}"], ROOT))


SCIENCE = ("world", "reconstruction", "planning")


@pytest.mark.parametrize("package", SCIENCE)
def test_the_science_returns_data_and_leaves_the_words_to_reporting(package):
    """No science module imports laeutils.reporting, and none writes a claim's verdict or a Markdown table: they
    return rows and metrics; laeutils/reporting/ turns them into text."""
    for f in sorted((ROOT / "laeutils" / package).glob("*.py")):
        src = f.read_text()
        imported = [n.module for n in ast.walk(ast.parse(src)) if isinstance(n, ast.ImportFrom) and n.module] + \
                   [a.name for n in ast.walk(ast.parse(src)) if isinstance(n, ast.Import) for a in n.names]
        assert not [m for m in imported if m.startswith("laeutils.reporting")], f"{f.name} imports reporting"
        assert '"does not hold"' not in src and '"---|"' not in src, f"{f.name} writes report text"


def test_the_package_imports_no_study():
    """Issue 42 item 2: studies/ sits beside the pipeline, so that no stage depends on an investigation; a study
    imports laeutils, never the reverse."""
    import ast

    offenders = []
    for f in sorted((ROOT / "laeutils").rglob("*.py")):
        for node in ast.walk(ast.parse(f.read_text())):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [node.module or ""] if isinstance(node, ast.ImportFrom) else []
            offenders += [f"{f.relative_to(ROOT)}: {n}" for n in names if n.split(".")[0] in ("studies", "benchmarks")]
    assert not offenders, offenders


def _upstream(stages: dict, targets) -> set[str]:
    """The stages `dvc repro TARGETS` runs: the targets and every stage whose outputs they depend on, transitively
    (an output inside a dependency folder counts, as DVC links it)."""
    def feeds(a, b):
        return any(o == d or o.startswith(d.rstrip("/") + "/") for o in stages[a][1] for d in stages[b][0])

    reach, todo = set(targets), list(targets)
    while todo:
        b = todo.pop()
        for a in stages:
            if a not in reach and feeds(a, b):
                reach.add(a)
                todo.append(a)
    return reach


def test_make_repro_runs_every_stage_but_the_studies_and_make_studies_runs_those():
    """pool.REPRO's `dvc repro` targets reach every stage of the main pipeline (notebook 01, read by no stage, by
    name); the rest are the studies, which `make studies` names."""
    from laeutils.pipeline.pool import REPRO

    raw = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]
    stages = {}
    for name, s in raw.items():
        s = s.get("do", s)
        entries = lambda key: [next(iter(x)) if isinstance(x, dict) else x for x in s.get(key, [])]  # noqa: E731
        stages[name] = ({d.split("#")[0].strip() for d in entries("deps")}, entries("outs") + entries("metrics"))
    targets = [t for step in REPRO if isinstance(step, tuple) and step[:2] == ("dvc", "repro") for t in step[2:]]
    left = set(stages) - _upstream(stages, targets)
    makefile = (ROOT / "Makefile").read_text()
    studies = makefile[makefile.index("studies: env"):makefile.index("\ntest: env")]
    assert left == {"planning_settings", "recmae_scaling", "training_seeds"}, left
    assert all(name in studies for name in left)
