"""The README's numbers cannot drift: its results block is generated from the committed metrics,
and the rest quotes no result (only the paper's numbers, checked against docs/paper_reported.yaml)."""
import json
import re
from pathlib import Path

import yaml

from laeutils.core.paths import project_root
from laeutils.reporting import summary

ROOT = project_root(Path(__file__).parent)
README = (ROOT / "README.md").read_text()


def test_the_summary_block_is_what_the_committed_metrics_give():
    assert summary.readme_block(README) == summary.headline(ROOT / "results"), \
        "README summary block is stale: run `.venv/bin/python -m laeutils.reporting.summary --readme`"
    assert (ROOT / "results" / "summary.md").read_text() == summary.render(ROOT / "results"), \
        "results/summary.md is stale: run `dvc repro summary`"
    assert (ROOT / "results" / "timings" / "stages.md").read_text() == summary.stage_times(ROOT / "results"), \
        "results/timings/stages.md is stale: run `python -m laeutils.reporting.summary --times`"
    assert "this run" not in summary.render(ROOT / "results"), "a measured time in results/summary.md (issue 43 item 7)"


def test_outside_the_block_the_findings_quote_only_the_papers_numbers():
    outside = README.split(summary.START)[0] + README.split(summary.END)[1]
    findings = outside.split("## What we find", 1)[1].split("\n## ", 1)[0]
    assert "dB²" not in findings.replace("(dB²", "")
    reported = yaml.safe_load((ROOT / "docs" / "paper_reported.yaml").read_text())
    paper_numbers = {f"{v:.2f}" for v in _values(reported)}
    for number in re.findall(r"\d+\.\d+", findings):
        assert number in paper_numbers, f"README findings quote {number}, which no file backs"


def _values(obj):
    if isinstance(obj, dict):
        for v in obj.values():
            yield from _values(v)
    elif isinstance(obj, list):
        for v in obj:
            yield from _values(v)
    elif isinstance(obj, (int, float)) and not isinstance(obj, bool):
        yield float(obj)


def test_summary_renders_missing_metrics_as_dashes(tmp_path):
    (tmp_path / "metrics").mkdir()
    (tmp_path / "metrics" / "reconstruction.json").write_text(
        '{"kriging": {"rho_10": {"mse_db2": 0.5, "mse_db2_std": 0.01}, "rho_3": {"mse_db2": 1.25, "mse_db2_std": 0.02}}}')
    text = summary.headline(tmp_path)
    assert "| Kriging | 0.500 ± 0.010 | 1.250 ± 0.020 |" in text
    assert "RecMAE" not in text.split("\n\n")[1]  # no row for a method without metrics


def test_paper_comparison_joins_the_parts_in_order_and_says_what_is_missing(tmp_path):
    (tmp_path / "comparison").mkdir()
    (tmp_path / "comparison" / "planning.md").write_text("# planning\n")
    text = summary.paper_comparison(tmp_path)
    assert "# planning" in text and "Missing parts: reconstruction.md" in text
    (tmp_path / "comparison" / "reconstruction.md").write_text("# Table II\n\n")
    text = summary.paper_comparison(tmp_path)
    assert text.index("# Table II") < text.index("# planning") and "planning_settings.md, ablations.md" in text
    for part in ("planning_settings", "ablations", "training_seeds", "recmae_scaling"):
        (tmp_path / "comparison" / f"{part}.md").write_text(f"# {part}\n")
    text = summary.paper_comparison(tmp_path)
    assert text.index("# planning\n") < text.index("# planning_settings") < text.index("# ablations")
    assert text.index("# Table II") < text.index("# training_seeds") < text.index("# recmae_scaling") < text.index("# planning\n")
    assert "Missing" not in text


def test_committed_paper_comparison_is_the_join_of_its_parts():
    assert (ROOT / "results" / "paper_comparison.md").read_text() == summary.paper_comparison(ROOT / "results")


def test_headline_metrics_are_the_committed_numbers_and_few():
    """results/headline.json is what `dvc metrics show` prints: the numbers of Table II, Fig. ex2_1 and the ablations,
    taken from the detailed metrics files (no more than 40 keys, so the view stays readable)."""
    committed = json.loads((ROOT / "results" / "headline.json").read_text())
    assert committed == summary.headline_metrics(ROOT / "results"), "results/headline.json is stale: `dvc repro summary`"
    leaves = [v for group in committed.values() for v in group.values()]
    n = sum(len(v) if isinstance(v, dict) else 1 for v in leaves)
    assert 10 <= n <= 40
    recon = json.loads((ROOT / "results" / "metrics" / "reconstruction.json").read_text())
    assert committed["table_II"]["kriging"]["rho_3"] == recon["kriging"]["rho_3"]["mse_db2"]


def test_headline_metrics_leave_out_what_is_missing(tmp_path):
    (tmp_path / "metrics").mkdir()
    (tmp_path / "metrics" / "reconstruction.json").write_text('{"kriging": {"rho_10": {"mse_db2": 0.5}}}')
    (tmp_path / "metrics" / "ablations.json").write_text('{"uavs": {"2": {"stage1": {"madp": 12.5}}, "3": {"tuned": {}}}}')
    assert summary.headline_metrics(tmp_path) == {"table_II": {"kriging": {"rho_10": 0.5}}, "fig_ex2_3": {"2": 12.5}}


def test_the_headline_is_the_only_metrics_file_dvc_shows():
    stages = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]
    declared = [m for s in stages.values() for m in (s.get("do", s).get("metrics") or [])]
    # the headline alone (tests/test_scaleout.py reads a queued seed's ablations.json from the experiment's commit)
    assert sorted(next(iter(m)) if isinstance(m, dict) else m for m in declared) == ["results/headline.json"]


def test_summary_ablation_tables_show_madp_with_its_seed_std_and_only_the_evaluated_yardsticks(tmp_path):
    (tmp_path / "metrics").mkdir()
    cell = lambda madp, std, seeds: {"stage1": {"madp": madp, "madp_std": std, "seeds": seeds, "random": 300.0,  # noqa: E731
                                                "greedy": 250.0, "static": 280.0}}
    (tmp_path / "metrics" / "ablations.json").write_text(json.dumps(
        {"episodes": 500, "test_episodes": 10, "yardsticks": ["random", "greedy", "static"],
         "spacing": {"16": cell(140.0, 2.5, 2), "none": cell(500.0, 10.0, 2)}}))
    text = summary.headline(tmp_path)
    assert "MADP (500 training episodes, 2 seed(s) per configuration, mean ± std) beside Random, Greedy, Static UAVs," \
        in text
    assert "| MADP | 140.00 ± 2.50 | 500.00 ± 10.00 |" in text and "| Greedy | 250.00 | 250.00 |" in text
    assert "oracle" not in text.split("Ablation over", 1)[1].split("\n\n", 2)[1]  # no row for an unevaluated yardstick


def test_the_readme_is_a_front_door():
    """Issue 43 item 1: at most 250 lines, no commit hashes (provenance lives in docs/provenance.md), the two
    commands first, and every docs page it links exists."""
    lines = README.splitlines()
    assert len(lines) <= 250, f"README.md has {len(lines)} lines"
    assert not re.findall(r"`[0-9a-f]{7,40}`", README), "README.md quotes a commit hash"
    assert README.index("make repro") < README.index("## What we find") and "make test" in README.split("## What we find")[0]
    for link in re.findall(r"\]\(([^)#]+)\)", README):
        assert (ROOT / link).exists(), f"README links {link}, which does not exist"


def test_the_run_times_block_is_what_the_committed_benchmarks_give():
    assert summary.readme_block(README, summary.TIMES_START, summary.TIMES_END) == summary.run_times(ROOT / "results"), \
        "README run-times block is stale: run `.venv/bin/python -m laeutils.reporting.summary --readme`"


def _numbers(obj, key=""):
    """Every number of a JSON or YAML value; a duration in seconds (a key ending in `_s`) also in minutes and hours."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _numbers(v, str(k))
    elif isinstance(obj, list):
        for v in obj:
            yield from _numbers(v, key)
    elif isinstance(obj, (int, float)) and not isinstance(obj, bool):
        yield float(obj)
        if key.endswith("_s"):
            yield from (obj / 60, obj / 3600)


def _backed() -> set[str]:
    """The decimal strings a document may quote: every number of results/, checkpoints/ and the studies' results
    (JSON, and the text of Markdown, CSV and TXT files), of the paper's numbers and of the profiles, at 0-4
    decimals (and as a percentage)."""
    out = set()

    def add(v):
        for d in range(5):
            out.add(f"{abs(v):.{d}f}")
            if abs(v) <= 1:
                out.add(f"{100 * abs(v):.{d}f}")

    for f in [*ROOT.glob("results/**/*.json"), *ROOT.glob("checkpoints/**/*.json"), *ROOT.glob("studies/*/results/*.json")]:
        for v in _numbers(json.loads(f.read_text())):
            add(v)
    for f in [*ROOT.glob("results/**/*.md"), *ROOT.glob("results/**/*.csv"), *ROOT.glob("results/**/*.txt"),
              *ROOT.glob("studies/*/results/*.md")]:
        out.update(re.findall(r"\d+\.\d+", f.read_text()))
    for name in ("docs/paper_reported.yaml", "profiles.yaml"):
        for v in _numbers(yaml.safe_load((ROOT / name).read_text())):
            add(v)
    return out


def test_every_number_in_the_readme_and_docs_is_backed_by_a_results_file():
    """Issue 43 item 1: a decimal number in README.md or docs/*.md (outside code spans) is one that a results file,
    the paper's numbers or the profiles hold, at the precision it is printed with: prose cannot invent a number,
    and a number a rerun removed from results/ fails here until the prose follows."""
    backed, unbacked = _backed(), {}
    for doc in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")), *sorted(ROOT.glob("studies/**/README.md"))]:
        text = re.sub(r"`[^`]*`", "", doc.read_text())  # commands, paths and parameter names
        text = re.sub(r"arXiv \d+\.\d+", "", text)
        for number in re.findall(r"(?<![\w.])\d+\.\d+(?![\w.])", text):
            if number not in backed:
                unbacked.setdefault(doc.relative_to(ROOT).as_posix(), []).append(number)
    assert not unbacked, f"numbers no results file backs: {unbacked}"


def test_the_avx2_line_says_what_the_held_run_changed_outside_the_timings(tmp_path):
    """benchmarks/fresh_repro.py --isa avx2: the README's line reports its own file's verdict, never a fixed one."""
    bench = tmp_path / "benchmarks"
    bench.mkdir()
    run = {"env_s": 60.0, "repro_s": 540.0, "jobs_computed": 0, "verify_last_line": "3 metrics, 0 mismatched",
           "cpu": {"model": "AMD EPYC", "simd": ["avx2", "avx512f"]}, "changed_outside_timings": []}
    (bench / "fresh_repro_avx2_emulated.json").write_text(json.dumps(run))
    line = summary.run_times(tmp_path)
    assert "10.0 min" in line and "on a CPU with AVX-512)" in line and "nothing changed outside" in line
    (bench / "fresh_repro_avx2_emulated.json").write_text(json.dumps({**run, "changed_outside_timings": ["a", "b"]}))
    assert "2 files changed outside" in summary.run_times(tmp_path)


def test_the_make_test_line_says_when_its_lint_failed(tmp_path):
    """A timing of a suite whose ruff failed is no timing of a passing `make test`: the line says so."""
    bench = tmp_path / "benchmarks"
    bench.mkdir()
    run = {"fresh_clone": {"make_env_s": 60.0}, "lint_s": 0.0, "pytest_s": 420.0, "outcomes": {"passed": 3},
           "lint_exit": 0, "cpu": {"model": "AMD EPYC", "simd": ["avx2"]}}
    (bench / "test_suite.json").write_text(json.dumps(run))
    assert "8.0 min" in summary.run_times(tmp_path) and "ruff failed" not in summary.run_times(tmp_path)
    (bench / "test_suite.json").write_text(json.dumps({**run, "lint_exit": 1}))
    assert "3 passed, ruff failed (exit 1)" in summary.run_times(tmp_path)


def test_the_scratch_line_says_what_verify_found_and_whether_the_run_failed(tmp_path):
    """benchmarks/fresh_repro.py --scratch retrains everything: its line carries verify's verdict and a failed run's
    exit, never the time alone."""
    bench = tmp_path / "benchmarks"
    bench.mkdir()
    run = {"env_s": 60.0, "repro_s": 8340.0, "repro_exit": 0, "verify_last_line": "5 metrics, 2 mismatched",
           "cpu": {"model": "AMD EPYC", "simd": ["avx2"]}}
    (bench / "fresh_repro_scratch.json").write_text(json.dumps(run))
    line = summary.run_times(tmp_path)
    assert "140.0 min (AMD EPYC, AVX2)" in line and "5 metrics, 2 mismatched" in line and "failed" not in line
    (bench / "fresh_repro_scratch.json").write_text(json.dumps({**run, "repro_exit": 2}))
    assert "AVX2, `make repro-scratch` failed (exit 2))" in summary.run_times(tmp_path)
