"""results/summary.md: the headline numbers, written from the metrics files (never typed by hand).

    python -m laeutils.reporting.summary                 # write results/summary.md from results/metrics, results/timings
    python -m laeutils.reporting.summary --readme        # also refresh the README's summary and run-times blocks

It also writes results/headline.json, the ~30 numbers `dvc metrics show` and `dvc exp show` print (the stage's
`metrics:`): Table II, Fig. ex2_1 under the stage1 reward, and MADP over the ablations (Figs. ex2_2, ex2_3).
The detailed metrics files stay outputs of their stages (ablations.json is a metrics file too: the queued-seed
test reads it from `dvc exp show`).

The README quotes the block between `<!-- summary:start -->` and `<!-- summary:end -->` verbatim;
a test checks that it equals what this module writes from the committed metrics.
"""
from __future__ import annotations

import argparse
import fnmatch
import json
import textwrap
from pathlib import Path

from laeutils.core import names
from laeutils.core import params as P
from laeutils.core.io import atomic_write_text, load_json, significant, write_settled
from laeutils.core.paths import project_root, rel
from laeutils.reporting import verdicts
from laeutils.reporting.run_times import TIMES_END, TIMES_START, run_times
from laeutils.reporting.text import minutes, num

START, END = "<!-- summary:start -->", "<!-- summary:end -->"
RECON = tuple((s, names.RECONSTRUCTORS[s]) for s in ("recmae", "recmae_tps", "ae", "kriging", "tps", "genie"))
PLANNERS = tuple((s, names.PLANNERS[s]) for s in ("madp", "cnn_attention", "cnn")) + (
    ("madp_tuned", "MADP trained on the tuned reward"),) + tuple(
    (s, names.PLANNERS[s]) for s in ("random", "lawnmower", "greedy", "static", "oracle", "present_oracle", "open_loop",
                                     "floor"))
STAGES = (("01_channel_model", "channel_model"), ("02_dataset", "dataset"), ("03_recmae_training", "recmae"),
          ("04_baselines", "baselines"), ("05_planning_reconstructor", "planning_reconstructor"), ("06_planning", "planning"),
          ("07_planner_*", "train_planner (all runs)"), ("08_planning_comparison", "planning_comparison"),
          ("09_planning_settings", "planning_settings (study)"), ("10_ablations", "ablations"),
          ("11_recmae_scaling", "recmae_scaling (study)"), ("12_training_seeds", "training_seeds (study)"))
# results/comparison/<part>.md, joined into results/paper_comparison.md in this order
PARTS = ("reconstruction", "training_seeds", "recmae_scaling", "planning", "planning_settings", "ablations")


STUDIES = "studies"  # results/studies/{metrics,timings,comparison}: notebooks 09, 11, 12 (`make studies`)
TIMES_FILE = "timings/stages.md"  # stage_times, under the results folder
STUDY_STAGES = ("09_", "11_", "12_")  # their timing files' prefixes


def _jsons(results: Path, sub: str) -> dict:
    """{stem: contents} of results/<sub>/*.json and results/studies/<sub>/*.json (the studies')."""
    files = sorted((results / sub).glob("*.json")) + sorted((results / STUDIES / sub).glob("*.json"))
    return {p.stem: load_json(p) for p in files}


def pool_phases(results: Path, studies: bool = False) -> list[dict]:
    """results/timings/pool/<phase>.json of the last `make repro` (laeutils.pipeline.pool), or with `studies`
    results/studies/timings/pool/<phase>.json of the last `make studies`."""
    folder = Path(results) / (f"{STUDIES}/timings" if studies else "timings") / "pool"
    phases = [load_json(p) for p in sorted(folder.glob("*.json"))]
    return sorted(phases, key=lambda p: p.get("step", 0))  # in the order make repro runs them


def _pooled_rows(label: str, stages: list[dict], phases: list[dict]) -> list[str]:
    """A row per pool phase and the total row of `label`: the stages' times plus each phase's wall time; from
    scratch, the phase's jobs counted on its workers (makespan) in place of their sum, which the stages hold."""
    rows, this = [], sum(t["wall_s"] for t in stages)
    scratch = sum(t.get("from_scratch_s", t["wall_s"]) for t in stages)
    for p in phases:  # the pool's jobs ran apart, two at a time: their wall time, not their sum
        rows.append(f"| pool: `{p['phase']}` ({p['workers']} workers) | {minutes(p['wall_s'])} | "
                    f"{minutes(p['from_scratch_makespan_s'])} |")
        this += p["wall_s"]
        scratch += p["from_scratch_makespan_s"] - p["jobs_from_scratch_s"]
    return rows + [f"| {label} | {minutes(this)} | {minutes(scratch)} |"]


def _get(d: dict, *keys):
    for k in keys:
        if not isinstance(d, dict) or k not in d:
            return None
        d = d[k]
    return d


HEADLINE_RECON = ("recmae", "recmae_tps", "ae", "kriging", "tps")
HEADLINE_PLANNERS = ("madp", "cnn_attention", "cnn", "random", "static", "greedy", "open_loop", "present_oracle", "oracle",
                     "floor")


ABLATION_ROWS = (("madp", "MADP"), ("random", "Random"), ("greedy", "Greedy"), ("static", "Static UAVs"),
                 ("oracle", "One-step oracle"), ("floor", "Placement floor"))


def _ablation_cell(abl: dict, sweep: str, value: str, slug: str) -> str:
    """One number of the README's ablation tables: MADP as mean ± std over seeds (std with two seeds or more)."""
    d = _get(abl, sweep, value, "stage1") or {}
    std = d.get("madp_std") if slug == "madp" and (d.get("seeds") or 0) > 1 else None
    return num(d.get(slug), ".2f") + (f" ± {std:.2f}" if std is not None else "")


def headline_metrics(results: str | Path) -> dict:
    """results/headline.json: {table_II: {method: {rho_P: MSE dB²}}, fig_ex2_1: {planner: cumulative MSE dB², stage1},
    fig_ex2_2: {static spacing (cells): MADP's cumulative MSE dB², stage1}, fig_ex2_3: {UAVs: the same}}; a number
    missing from the metrics files is left out, never filled in."""
    m = _jsons(Path(results), "metrics")
    recon, plan, abl = m.get("reconstruction", {}), _get(m, "planning", "stage1") or {}, m.get("ablations", {})
    out = {"table_II": {slug: {rho: v["mse_db2"] for rho, v in recon[slug].items() if "mse_db2" in v}
                        for slug in HEADLINE_RECON if slug in recon},
           "fig_ex2_1": {slug: plan[slug]["cumulative_mse_db2"] for slug in HEADLINE_PLANNERS if slug in plan},
           **{fig: {str(v): abl[sweep][v]["stage1"]["madp"] for v in abl.get(sweep, {})
                    if _get(abl, sweep, v, "stage1", "madp") is not None}
              for fig, sweep in (("fig_ex2_2", "spacing"), ("fig_ex2_3", "uavs"))}}
    return {k: v for k, v in out.items() if v}


def headline(results: str | Path, params: dict | None = None) -> str:
    """The block the README quotes: Table II, the planners' cumulative MSE, the ablations (the stage times are
    `stage_times`'). The profile's facts (test
    slots, UAVs, spacing) come from `params` (default: params.yaml, whose values the pipeline ran with)."""
    results = Path(results)
    params = P.load() if params is None else params
    ds, ab = params["dataset"], params["ablations"]
    m = _jsons(results, "metrics")
    rec, recon, plan = m.get("recmae", {}), m.get("reconstruction", {}), m.get("planning", {})
    rhos = sorted({k for v in recon.values() for k in v}, key=lambda k: -int(k.split("_")[1])) or ["rho_10", "rho_5", "rho_3"]
    lines = [f"Profile of these numbers: `{_profile(results)}`. MSE in dB² over all cells of the "
             f"{ds['test_episodes'] * ds['slots_per_episode']} test slots, "
             "mean ± std over mask seeds (`results/metrics/reconstruction.json`).", "",
             "| method | " + " | ".join(f"ρ = {r.split('_')[1]} %" for r in rhos) + " |",
             "|---|" + "---|" * len(rhos)]
    for slug, name in RECON:
        if slug in recon:
            cells = [f"{num(_get(recon, slug, r, 'mse_db2'), '.3f')} ± {num(_get(recon, slug, r, 'mse_db2_std'), '.3f')}"
                     for r in rhos]
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
    if rec:
        lines += ["", f"RecMAE: D = {_get(rec, 'model', 'embed_dim')}, {_get(rec, 'model', 'encoder_layers')} + "
                      f"{_get(rec, 'model', 'decoder_layers')} layers, {_get(rec, 'model', 'epochs')} epochs, "
                      f"{num(_get(rec, 'params_m'), '.2f')} M parameters, "
                      f"{num((_get(rec, 'train_time_s') or 0) / 60, '.1f')} min of training."]
    seeds = m.get("training_seeds", {})
    if seeds.get("spread"):
        lines += ["", f"Over training seeds {seeds['training_seeds']} (beyond the paper; mean ± std over training seeds of "
                      "each run's mean over mask seeds, dB²; `results/studies/metrics/training_seeds.json`, `make studies`):", "",
                  "| method | " + " | ".join(f"ρ = {r.split('_')[1]} %" for r in rhos) + " |", "|---|" + "---|" * len(rhos)]
        for slug, per in seeds["spread"].items():  # keyed by slug (older files: by name)
            lines.append(f"| {dict(RECON).get(slug, slug)} | " + " | ".join(
                f"{num(_get(per, r, 'mse_db2'), '.3f')} ± {num(_get(per, r, 'training_seed_std'), '.3f')}" for r in rhos) + " |")
        claims = seeds.get("claims", [])
        if claims:
            lines += ["", f"RecMAE-TPS below Kriging and TPS: holds at {sum(c['holds'] for c in claims)} and is established "
                          f"(≥ 2 training-seed stds) at {sum(c['established'] for c in claims)} of {len(claims)} "
                          "(baseline, ρ) pairs."]
    scal = m.get("recmae_scaling", {})
    if scal.get("fits"):
        to = scal["extrapolate_to"]
        lines += ["", f"RecMAE's test MSE extrapolated to {to} epochs by a power law per width (an extrapolation, beyond the "
                      "paper; dB², 95 % band; `results/studies/comparison/recmae_scaling.md`, `make studies`):", "",
                  "| fit | " + f"MSE at {to} epochs | b | epochs to Kriging | epochs to TPS |", "|---|---|---|---|---|"]
        for key, f in scal["fits"].items():
            e = lambda k: "never" if f.get(k) is None else f"{f[k]:,.0f}"  # noqa: E731
            band = f"({num(f.get('band_lo_db2'), '.3f')} – {num(f.get('band_hi_db2'), '.3f')})"
            lines.append(f"| {key} | {num(f.get(f'mse_at_{to}_db2'), '.3f')} {band} | "
                         f"{num(f.get('b'), '.2f')} | {e('epochs_to_Kriging')} | {e('epochs_to_TPS')} |")
        held = scal.get("held_out") or {}
        if held:
            first = next(iter(held.values()))
            lines += ["", f"Held-out test of the fit: Table II's RecMAE ({first['epochs']} epochs, the study's recipe), "
                          "predicted (95 % band) against measured, dB²: " + "; ".join(
                              f"ρ = {r.split('_')[1]} %: {num(h['predicted_db2'], '.3f')} ({num(h['band_lo_db2'], '.3f')} – "
                              f"{num(h['band_hi_db2'], '.3f')}) vs {num(h['measured_db2'], '.3f')}"
                              for r, h in held.items()) + "."]
        long = {k: v for k, v in (scal.get("long_run") or {}).items() if v.get("finished")}  # e<E>_rho_<percent>
        if long:
            e, to = next(iter(long.values()))["epochs"], scal["extrapolate_to"]
            base = _get(rec, "model", "epochs") if rec else None
            ratio = f" ({num(e / base, '.0f')} × Table II's {base})" if base else ""
            lines += ["", f"The long run: Table II's recipe over {e} epochs{ratio}, measured against Kriging / TPS, "
                          "and the power law refitted with it, dB²: " + "; ".join(
                              f"ρ = {k.split('_rho_')[1]} %: {num(v['measured_db2'], '.3f')} vs {num(v['Kriging_db2'], '.3f')}"
                              f" / {num(v['TPS_db2'], '.3f')}, refit at {to} epochs {num(v.get(f'refit_at_{to}_db2'), '.3f')}"
                              for k, v in long.items()) + "; below Kriging at "
                          f"{sum(v['below_Kriging'] for v in long.values())} of {len(long)} ρ."]
    if plan:
        kinds = [k for k in plan if k != "training"]
        lines += ["", f"Planners, cumulative MSE over the {ds['slots_per_episode']} slots (dB², {ds['test_episodes']} test "
                      "episodes × repeats; learned planners "
                      "mean ± std over training seeds; `results/metrics/planning.json`), by the reward's reconstructor "
                      "(`stage1` is the paper's protocol), and the share of the room from Random to the placement floor:", "",
                  "| planner | " + " | ".join(f"{k} | {k} room" for k in kinds) + " |", "|---|" + "---|---|" * len(kinds)]
        for slug, name in PLANNERS:
            if not any(slug in plan[k] for k in kinds):
                continue
            cells = []
            for k in kinds:
                std, room = _get(plan, k, slug, "std"), _get(plan, k, slug, "room_captured")
                cells += [num(_get(plan, k, slug, "cumulative_mse_db2"), ".2f") + (f" ± {std:.2f}" if std else ""),
                          num(room, ".0%")]
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
    abl = m.get("ablations", {})
    for sweep, title in (("spacing", f"static spacing (cells), {ab['spacing_sweep_uavs']} UAVs"),
                         ("uavs", f"UAVs, spacing {ab['uav_sweep_spacing']}")):
        if sweep not in abl:
            continue
        values = list(abl[sweep])
        shown = [(slug, name) for slug, name in ABLATION_ROWS
                 if any(_get(abl, sweep, v, "stage1", slug) is not None for v in values)]  # ablations.yardsticks
        seeds = sorted({_get(abl, sweep, v, "stage1", "seeds") for v in values} - {None})
        lines += ["", f"Ablation over the {title}: MADP ({abl.get('episodes')} training episodes, "
                      f"{'/'.join(map(str, seeds))} seed(s) per configuration"
                      + (", mean ± std" if seeds and max(seeds) > 1 else "") + ") beside "
                      + ", ".join(name for slug, name in shown[1:]) + ", cumulative MSE (dB², stage1 reward, first "
                      f"{abl.get('test_episodes') or 'all'} test episodes; `results/metrics/ablations.json`):", "",
                  "| | " + " | ".join(values) + " |", "|---|" + "---|" * len(values)]
        for slug, name in shown:
            lines.append(f"| {name} | " + " | ".join(_ablation_cell(abl, sweep, v, slug) for v in values) + " |")
    lines += ["", f"Wall time per stage, in the run that wrote these results and from scratch: `results/{TIMES_FILE}` "
                  "(a measurement, rewritten by every run; the science above is not)."]
    return "\n".join(lines) + "\n"


def stage_times(results: str | Path) -> str:
    """results/timings/stages.md: each stage's wall time in the run that wrote results/timings/ and from scratch,
    the pool phases, the main pipeline's and the studies' totals. Written by `--times` at the end of `make repro`
    and `make studies`, apart from results/summary.md, so that a rerun rewrites only the timing folders."""
    results = Path(results)
    times = _jsons(results, "timings")
    lines = ["# Wall time per stage", "", "Generated by `python -m laeutils.reporting.summary --times` from "
             "`results/timings/` (and `results/studies/timings/`); do not edit by hand."]
    if not times:
        return "\n".join(lines + ["", "No stage has run yet."]) + "\n"
    threads = sorted({t["threads"] for t in times.values()})
    on = (f"{threads[0]} CPU threads" if len(threads) == 1 else
          f"{' or '.join(map(str, threads))} CPU threads (each stage's in its file; a stage run with 1 thread beside "
          "another job takes longer than alone)")
    lines += ["", f"Wall time per stage on {on} (`results/timings/`): "
                  "in the run that wrote these results, and estimated for a run without checkpoints "
                  "(training resumed from a persisted checkpoint is counted at the time its epochs took). "
                  "A stage's from-scratch time counts the work the pool did for it (its trainings, its cached "
                  "results) as if the stage ran it, one job at a time; the main pipeline's counts the pool's "
                  "jobs on its workers, the longest first (`results/timings/pool/`):", "",
              "| stage | this run | from scratch |", "|---|---|---|"]
    for nb, stage in STAGES:
        group = [t for name, t in times.items() if fnmatch.fnmatch(name, nb)]
        if group:
            this, scr = sum(t["wall_s"] for t in group), sum(t.get("from_scratch_s", t["wall_s"]) for t in group)
            lines.append(f"| `{stage}` | {minutes(this)} | {minutes(scr)} |")
    studies = [t for name, t in times.items() if name.startswith(STUDY_STAGES)]
    main = [t for name, t in times.items() if not name.startswith(STUDY_STAGES)]
    lines += _pooled_rows("main pipeline (`make repro`)", main, pool_phases(results))
    if studies:  # notebooks 09 and 11's pool phases
        lines += _pooled_rows("the studies (`make studies`)", studies, pool_phases(results, studies=True))
    untimed = {name: t["cache_reused_untimed"] for name, t in times.items() if t.get("cache_reused_untimed")}
    if untimed:
        lines += ["", "From scratch is an underestimate: " + ", ".join(f"{n} reused {k} cached results" for n, k in
                  untimed.items()) + " written before the cache kept compute times (counted at 0 s)."]
    return "\n".join(lines) + "\n"


def _profile(results: Path) -> str:
    times = list(_jsons(results, "timings").values())
    profiles = sorted({t["profile"] for t in times})
    return ", ".join(profiles) if profiles else "unknown"


def render(results: str | Path, params: dict | None = None) -> str:
    return ("# Summary of this commit's results\n\nGenerated by `python -m laeutils.reporting.summary` (DVC stage `summary`) "
            "from `results/metrics/`; do not edit by hand. The paper's numbers and which of "
            "its claims hold: `results/paper_comparison.md`.\n\n" + headline(results, params))


def decisions(results: str | Path, distillation: str | Path | None = None) -> str:
    """`verdicts.render` on this results folder: its metrics, notebook 11's (`make studies`), its profile, and the
    distillation study's result file when there is one."""
    results = Path(results)
    scaling = results / STUDIES / "metrics" / "recmae_scaling.json"
    study = load_json(Path(distillation)) if distillation and Path(distillation).is_file() else None
    return verdicts.render(_jsons(results, "metrics"), load_json(scaling) if scaling.is_file() else {},
                           _profile(results), study)


def paper_comparison(results: str | Path, distillation: str | Path | None = None) -> str:
    """results/paper_comparison.md: the two verdicts (`decisions`; distillation: the study's result file, the
    project's by default), then the parts the notebooks write (results/comparison/<part>.md), in order."""
    results = Path(results)
    distillation = project_root() / verdicts.DISTILLATION if distillation is None else distillation
    parts = [next((f for f in (results / "comparison" / f"{p}.md", results / STUDIES / "comparison" / f"{p}.md")
                   if f.is_file()), results / "comparison" / f"{p}.md") for p in PARTS]
    texts = [f.read_text().rstrip("\n") for f in parts if f.is_file()]
    missing = [f.name for f in parts if not f.is_file()]
    head = ("<!-- Joined by `python -m laeutils.reporting.summary` from results/comparison/*.md; do not edit by hand. -->\n\n")
    tail = f"\n\n(Missing parts: {', '.join(missing)}: run the pipeline.)" if missing else ""
    return head + decisions(results, distillation) + "\n\n" + "\n\n".join(texts) + tail + "\n"


def compact(results: str | Path, width: int = 120, params: dict | None = None) -> str:
    """Table II and the planners' table of `headline`, their introductions wrapped to `width` columns: what
    `make status` shows beside the stale stages (at most 40 lines in all; results/summary.md has the rest)."""
    paragraphs = headline(results, params).split("\n\n")
    keep = [paragraphs[0], paragraphs[1]] + [p for i, p in enumerate(paragraphs) if p.startswith("Planners, cumulative MSE")
                                             for p in paragraphs[i:i + 2]]
    return "\n\n".join("\n".join(ln if ln.startswith("|") else textwrap.fill(ln, width) for ln in p.splitlines())
                       for p in keep) + "\n"


def readme_block(readme: str, start: str = START, end: str = END) -> str:
    """The text between a pair of markers of the README (by default the summary's)."""
    if start not in readme or end not in readme:
        raise ValueError(f"the README has no {start} ... {end} block")
    return readme.split(start, 1)[1].split(end, 1)[0].strip("\n") + "\n"


def replace_block(readme: str, text: str, start: str = START, end: str = END) -> str:
    """`readme` with the block between `start` and `end` replaced by `text`."""
    readme_block(readme, start, end)  # raises without markers
    head, rest = readme.split(start, 1)
    return head + start + "\n" + text + end + rest.split(end, 1)[1]


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(prog="python -m laeutils.reporting.summary", description=__doc__.splitlines()[0])
    ap.add_argument("--results", default=None, help="results folder (default: the project's results/)")
    ap.add_argument("--readme", action="store_true", help="also refresh the README's summary block")
    ap.add_argument("--print", action="store_true", help="print the summary of the current results, write nothing")
    ap.add_argument("--times", action="store_true", help=f"write results/{TIMES_FILE} only (the end of make repro / studies)")
    args = ap.parse_args(argv)
    root = project_root()
    results = Path(args.results) if args.results else root / "results"
    if args.print:
        print(headline(results))
        return
    if args.times:
        atomic_write_text(results / TIMES_FILE, stage_times(results))
        print(f"wrote {rel(results / TIMES_FILE)}")
        return
    write_settled(results / "summary.md", render(results))  # each kept when it holds the same result (float rounding)
    write_settled(results / "headline.json",
                  json.dumps(significant(headline_metrics(results)), indent=1, sort_keys=True) + "\n")
    write_settled(results / "paper_comparison.md", paper_comparison(results))
    print(f"wrote {rel(results / 'summary.md')} and {rel(results / 'paper_comparison.md')}")
    if args.readme:
        path = root / "README.md"
        text = replace_block(path.read_text(), headline(results))
        atomic_write_text(path, replace_block(text, run_times(results), TIMES_START, TIMES_END))
        print(f"refreshed the summary and run-times blocks of {path.name}")


if __name__ == "__main__":
    main()
