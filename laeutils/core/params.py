"""Parameters: three profiles of one set of sections, strictly validated.

`params.yaml` (what DVC tracks and `dvc exp run -S key=value` edits) holds the
resolved parameters of the active profile. `profiles.yaml` defines the profiles as
overrides of the paper's settings (Table I). Each section's keys, types, rules and
meanings are the fields of its dataclass in `laeutils.core.settings`:

    python -m laeutils.core.params use smoke      # rewrite params.yaml for the smoke profile
    python -m laeutils.core.params check          # validate params.yaml
    python -m laeutils.core.params docs           # regenerate docs/parameters.md's tables from laeutils/core/settings/

Every value is validated on load: an unknown key, a wrong type or an out-of-range
value raises `ParamError` naming the key, its value and what is allowed. The rules
between sections live here (`_check_cross`); those within a section in its class.
"""
from __future__ import annotations

import argparse
import copy
import inspect
from dataclasses import MISSING, Field, fields
from pathlib import Path

import yaml

from laeutils.core.io import atomic_write_text
from laeutils.core.paths import project_root, rel
from laeutils.core.settings import (  # noqa: F401 (the names' home is settings; callers import them from here too)
    ABLATION_YARDSTICKS,
    DEVICES,
    DOCUMENTED,
    FORMATION_NAMES,
    PLANNERS,
    PRECISIONS,
    REWARD_RECONSTRUCTORS,
    SECTIONS,
    ParamError,
    PlannerRun,
    Training,
    check,
    fail,
    hints,
)

PROFILES = ("smoke", "cpu", "paper")

# section -> key -> its dataclass field (type: the annotation; rule, allowed, unit, source, doc: its metadata)
SCHEMA: dict[str, dict[str, Field]] = {name: {f.name: f for f in fields(cls)} for name, cls in SECTIONS.items()}
RUN_SPEC: dict[str, Field] = {f.name: f for f in fields(PlannerRun)}  # one entry of `planner_runs`
RUN_OPTIONAL = tuple(k for k, f in RUN_SPEC.items() if f.default is not MISSING)


def check_values(section: str, values: dict) -> None:
    """Check `values` (keys of `section`, any subset) by the section's fields: the one set of rules, shared by the
    parameter files and the objects built directly (CartographyVecEnv). Raises ParamError."""
    types = hints(SECTIONS[section])
    for key, v in values.items():
        check(f"{section}.{key}", v, types[key], SCHEMA[section][key].metadata)


def validate(params: dict) -> dict:
    """Check every key against SCHEMA and the cross-key rules; return `params` unchanged."""
    if not isinstance(params, dict):
        raise ParamError(f"parameters must be a mapping, got {type(params).__name__}")
    if "profile" not in params:
        raise ParamError(f"parameter 'profile' is missing: expected one of {list(PROFILES)} "
                         "(regenerate params.yaml with `make profile PROFILE=...`)")
    for section, value in params.items():
        if section == "profile":
            if value not in PROFILES:
                fail("profile", value, f"one of {list(PROFILES)}")
            continue
        if section == "planner_runs":
            _validate_runs(value)
            continue
        if section not in SCHEMA:
            fail(section, value, f"a known section: {sorted(SCHEMA) + ['planner_runs', 'profile']}")
        if not isinstance(value, dict):
            fail(section, value, "a mapping of parameters")
        for key, v in value.items():
            if key not in SCHEMA[section]:
                fail(f"{section}.{key}", v, f"a known key of '{section}': {sorted(SCHEMA[section])}")
    if "planner_runs" not in params:
        raise ParamError("parameter section 'planner_runs' is missing")
    for section, keys in SCHEMA.items():
        for key in keys:
            if key not in params.get(section, {}):
                raise ParamError(f"parameter '{section}.{key}' is missing")
        SECTIONS[section](**params[section])  # each key's type and rule, then the section's own rules()
    _check_cross(params)
    return params


def _check_cross(p: dict) -> None:
    g, rm = p["grid"], p["recmae"]
    n_cells = p["grid"]["area_m"] / p["grid"]["cell_m"]
    if abs(n_cells - round(n_cells)) > 1e-9:
        fail("grid.cell_m", g["cell_m"], f"a cell size that divides grid.area_m = {g['area_m']}")
    if p["mobility"]["road_width_m"] >= g["area_m"]:
        fail("mobility.road_width_m", p["mobility"]["road_width_m"], f"a width < grid.area_m = {g['area_m']}")
    h = w = int(round(n_cells))
    t = p["dataset"]["frames_per_slot"]
    pt, ph, pw = rm["patch_size"]
    for name, size, patch in (("frames_per_slot T", t, pt), ("grid height H", h, ph), ("grid width W", w, pw)):
        if size % patch:
            fail("recmae.patch_size", rm["patch_size"], f"patch sizes dividing the {name} = {size}")
    if rm["embed_dim"] % rm["heads"] or rm["embed_dim"] % 2:
        fail("recmae.embed_dim", rm["embed_dim"], f"an even width divisible by recmae.heads = {rm['heads']}")
    pl = p["planning"]
    _check_formation("planning.init_positions", pl["init_positions"], pl["n_uavs"], h, w)
    for name, run in p["planner_runs"].items():
        _check_formation(f"planner_runs.{name}.n_uavs", pl["init_positions"], run["n_uavs"], h, w)
        if run["static_spacing"] is not None and run["static_spacing"] > h:
            fail(f"planner_runs.{name}.static_spacing", run["static_spacing"], f"at most {h} cells")
    _check_runs_distinct(p)
    ps = p["planning_settings"]
    for key in ("formations", "max_moves", "uav_footprints"):
        if len(set(ps[key])) != len(ps[key]):
            fail(f"planning_settings.{key}", ps[key], "a list without repeated values")
    for v in ps["max_moves"]:
        if v > h - 1:
            fail("planning_settings.max_moves", ps["max_moves"], f"moves of at most {h - 1} cells")
    for f in ps["formations"]:
        _check_formation("planning_settings.formations", f, pl["n_uavs"], h, w)
    ab = p["ablations"]
    _check_formation("ablations.spacing_sweep_uavs", pl["init_positions"], ab["spacing_sweep_uavs"], h, w)
    if ab["reward"] not in pl["rewards"]:
        fail("planning.rewards", pl["rewards"], f"a list that holds ablations.reward = {ab['reward']!r} "
              "(notebook 10's claims compare its runs under the reward they were trained on)")
    for key in ("test_episodes",):
        for sec in ("ablations", "planning_settings"):
            v = p[sec][key]
            if v is not None and v > p["dataset"]["test_episodes"]:
                fail(f"{sec}.{key}", v, f"at most dataset.test_episodes = {p['dataset']['test_episodes']}")
    pt_ = p["planner_training"]
    if h % pt_["pool"] or w % pt_["pool"]:
        fail("planner_training.pool", pt_["pool"], f"a factor dividing the {h} x {w} grid")
    n_tokens = (t // pt) * (h // ph) * (w // pw)
    for sec, key in (("recmae", "r_patch"), ("recmae", "r_patch_inference"), ("recmae_tps", "r_patch"),
                     ("recmae_tps", "r_patch_inference"), ("planning", "reward_r_patch")):
        if n_tokens - int(round(p[sec][key] * n_tokens)) < 1:
            fail(f"{sec}.{key}", p[sec][key], f"a ratio that leaves at least one of the {n_tokens} tokens visible")
    for key, values in (("evaluation.sensing_ratios", p["evaluation"]["sensing_ratios"]),
                        ("evaluation.mask_seeds", p["evaluation"]["mask_seeds"]),
                        ("planning_rec.spacings", p["planning_rec"]["spacings"])):
        if len(set(values)) != len(values):
            fail(key, values, "a list without repeated values")
    for key, bound in (("static_spacing", h), ("max_move", h - 1), ("uav_footprint", h), ("static_footprint", h),
                       ("history", p["dataset"]["slots_per_episode"])):
        v = pl[key]
        if v is not None and v > bound:
            fail(f"planning.{key}", v, f"at most {bound} on a {h} x {w} grid with {p['dataset']['slots_per_episode']} slots")
    if p["dataset"]["slots_per_episode"] < 2:
        fail("dataset.slots_per_episode", p["dataset"]["slots_per_episode"], "at least 2 (planning moves between slots)")
    sc = p["recmae_scaling"]
    for key in ("embed_dims", "epochs"):
        if len(set(sc[key])) != len(sc[key]):
            fail(f"recmae_scaling.{key}", sc[key], "a list without repeated values")
    for d in sc["embed_dims"]:
        if d % rm["heads"] or d % 2:
            fail("recmae_scaling.embed_dims", sc["embed_dims"], f"even widths divisible by recmae.heads = {rm['heads']}")
    if sum(e >= sc["fit_from_epochs"] for e in sc["epochs"]) < 2:
        fail("recmae_scaling.fit_from_epochs", sc["fit_from_epochs"],
              f"at most the second largest of recmae_scaling.epochs = {sc['epochs']} (a power law needs two budgets)")
    long, snaps = sc["long_run_epochs"], sc["long_run_snapshots"]
    if len(set(snaps)) != len(snaps) or any(e >= (long or 0) for e in snaps):
        fail("recmae_scaling.long_run_snapshots", snaps, f"distinct epochs below recmae_scaling.long_run_epochs = {long}")
    seeds = p["training_seeds"]["seeds"]
    if len(set(seeds)) != len(seeds):
        fail("training_seeds.seeds", seeds, "a list without repeated values")
    for sec in ("recmae", "recmae_tps", "ae"):
        if p[sec]["seed"] in seeds:
            fail("training_seeds.seeds", seeds, f"seeds other than {sec}.seed = {p[sec]['seed']} (that run is the main stage's)")
    if h % 8 or w % 8:
        fail("grid.cell_m", g["cell_m"], f"a grid of H = W divisible by 8 (the AE pools three times), got {h}")


def _check_formation(key: str, spec, n_uavs: int, h: int, w: int) -> None:
    if isinstance(spec, str):
        if spec == "centre" and n_uavs > 16:
            fail(key, n_uavs, "at most 16 UAVs with planning.init_positions = 'centre'")
        if spec in ("quadrants", "corners") and n_uavs > 4:
            fail(key, n_uavs, f"at most 4 UAVs with planning.init_positions = {spec!r} (or give the cells as a list)")
    elif len(spec) != n_uavs or any(not (0 <= r < h and 0 <= c < w) for r, c in spec):
        fail("planning.init_positions", spec, f"{n_uavs} [row, col] cells inside the {h} x {w} grid (for {key})")


def _validate_runs(runs) -> None:
    """planner_runs: run name -> {planner, reward, seed, static_spacing, n_uavs[, episodes]}; names are DVC stage keys."""
    if not isinstance(runs, dict) or not runs:
        fail("planner_runs", runs, "a non-empty mapping of run name -> {planner, reward, seed, static_spacing, n_uavs}")
    required = set(RUN_SPEC) - set(RUN_OPTIONAL)
    for name, run in runs.items():
        if not isinstance(name, str) or not name.replace("-", "").replace("_", "").isalnum():
            fail("planner_runs", name, "run names of letters, digits, '-' and '_' (they name DVC stages and folders)")
        if not isinstance(run, dict) or not required <= set(run) <= set(RUN_SPEC):
            fail(f"planner_runs.{name}", run, f"a mapping with the keys {sorted(required)} and optionally "
                  f"{list(RUN_OPTIONAL)}")
        types = hints(PlannerRun)
        for key, spec in RUN_SPEC.items():
            if key in run:
                check(f"planner_runs.{name}.{key}", run[key], types[key], spec.metadata)


def run_episodes(params: dict, run: dict) -> int:
    """Training episodes of a `planner_runs` entry: its own `episodes`, else planner_training.episodes."""
    return run.get("episodes") or params["planner_training"]["episodes"]


def _check_runs_distinct(p: dict) -> None:
    seen = {}
    for name, run in p["planner_runs"].items():
        sig = tuple(sorted({**run, "episodes": run_episodes(p, run)}.items(), key=lambda kv: kv[0]))
        if sig in seen:
            fail(f"planner_runs.{name}", run, f"a configuration not already run as planner_runs.{seen[sig]}")
        seen[sig] = name


def deep_merge(base: dict, override: dict, where: str = "") -> dict:
    """Return `base` updated recursively by `override`; an override key absent from base is an error, except
    under planner_runs (a profile may add runs, or an optional key such as `episodes` to one; RUN_SPEC checks them),
    where `run: null` drops a run of the base profile (the smoke profile trains fewer)."""
    out = copy.deepcopy(base)
    for k, v in override.items():
        key = f"{where}{k}"
        if where == "planner_runs." and v is None:
            if k not in out:
                fail(key, v, f"a run of the base profile to drop (null drops a run): one of {list(out)}")
            del out[k]
            continue
        if k not in out and not where.startswith("planner_runs."):
            fail(key, v, "a key that exists in the paper base profile")
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = deep_merge(out[k], v, key + ".")
        else:
            out[k] = copy.deepcopy(v)
    return out


def resolve_profile(profile: str, profiles_path: str | Path | None = None) -> dict:
    """The full, validated parameters of `profile` (smoke, cpu or paper) from profiles.yaml."""
    if profile not in PROFILES:
        fail("profile", profile, f"one of {list(PROFILES)}")
    path = Path(profiles_path) if profiles_path else project_root() / "profiles.yaml"
    spec = _load_yaml(path)
    params = deep_merge(spec["paper"], spec.get(profile) or {}) if profile != "paper" else copy.deepcopy(spec["paper"])
    params = {"profile": profile, **params}
    return validate(params)


def load(path: str | Path | None = None, profile: str | None = None) -> dict:
    """Validated parameters: those of `profile` if given, else the contents of params.yaml."""
    if profile:
        profiles = Path(path).parent / "profiles.yaml" if path else None
        return resolve_profile(profile, profiles)
    path = Path(path) if path else project_root() / "params.yaml"
    return validate(_load_yaml(path))


class _UniqueKeyLoader(yaml.SafeLoader):
    """A YAML loader that refuses a key given twice in one mapping (plain YAML keeps the last silently)."""


def _construct_mapping(loader, node, deep=False):
    seen = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise ParamError(f"key {key!r} appears twice in one section (lines {seen[key] + 1} and "
                             f"{key_node.start_mark.line + 1}): keep one")
        seen[key] = key_node.start_mark.line
    return yaml.SafeLoader.construct_mapping(loader, node, deep)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def _load_yaml(path: Path):
    try:
        return yaml.load(Path(path).read_text(), Loader=_UniqueKeyLoader)
    except ParamError as e:
        raise ParamError(f"{Path(path).name}: {e}") from None


def grid_shape(params: dict) -> tuple[int, int]:
    """(H, W) in cells."""
    n = int(round(params["grid"]["area_m"] / params["grid"]["cell_m"]))
    return n, n


def dump(params: dict) -> str:
    header = ("# Resolved parameters of the active profile; generated by `python -m laeutils.core.params use "
              f"{params['profile']}` from profiles.yaml.\n# Edit profiles.yaml for lasting changes; "
              "`dvc exp run -S section.key=value` for experiments.\n")
    out = {**params, "planner_runs": {k: _FlowDict(v) for k, v in params["planner_runs"].items()}} \
        if "planner_runs" in params else params
    return header + yaml.dump(out, Dumper=_Dumper, sort_keys=False, width=120)


class _Dumper(yaml.SafeDumper):
    """Block style for sections, flow style for lists ([P_t, P_h, P_w]) and planner_runs entries."""


class _FlowDict(dict):
    """A planner_runs entry: one line in params.yaml (adding a run or a seed is one line)."""


_Dumper.add_representer(list, lambda d, v: d.represent_sequence("tag:yaml.org,2002:seq", v, flow_style=True))
_Dumper.add_representer(_FlowDict, lambda d, v: d.represent_mapping("tag:yaml.org,2002:map", v, flow_style=True))


DOC = "docs/parameters.md"
MARKER = "<!-- below: generated from laeutils/core/settings/ by `python -m laeutils.core.params docs`; edit the fields there -->"


def _shown(v) -> str:
    """A value as YAML spells it, short: null, true, [2, 8, 8], 0.0003."""
    if v is None or isinstance(v, bool):
        return {None: "null", True: "true", False: "false"}[v]
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_shown(x) for x in v) + "]"
    if isinstance(v, float) and v != 0 and not 1e-2 <= abs(v) < 1e5:  # 1.5e-4, 1.8e9
        mantissa, exponent = f"{v:e}".split("e")
        return f"{mantissa.rstrip('0').rstrip('.')}e{int(exponent)}"
    return f"{v:g}" if isinstance(v, float) else str(v)


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def docs_tables() -> str:
    """The generated part of docs/parameters.md: per section its heading, its docstring and a table of its keys
    (unit, the paper / cpu / smoke values from profiles.yaml, source, meaning), from the fields' metadata."""
    values = {pr: resolve_profile(pr) for pr in ("paper", "cpu", "smoke")}
    out = []
    for cls in DOCUMENTED:
        out += [f"## `{cls.name}` {cls.title}".rstrip(), ""]
        doc = inspect.cleandoc(cls.__doc__ or "")
        out += [doc, ""] if doc else []
        if cls is PlannerRun:
            out += ["| key | unit | allowed | source | meaning |", "|---|---|---|---|---|"]
        else:
            out += ["| key | unit | value (paper / cpu / smoke) | source | meaning |", "|---|---|---|---|---|"]
        shared = {f.name for f in fields(Training)} if issubclass(cls, Training) else set()
        for f in sorted(fields(cls), key=lambda f: f.name in shared):  # a model's own keys, then its optimiser's
            unit, source, meaning = cls.notes.get(f.name) or (f.metadata["unit"], f.metadata["source"], f.metadata["doc"])
            if cls is PlannerRun:
                shown = f.metadata["allowed"] + (" (optional)" if f.default is not MISSING else "")
            else:
                seen = [_shown(values[pr][cls.name][f.name]) for pr in ("paper", "cpu", "smoke")]
                shown = seen[0] if len(set(seen)) == 1 else " / ".join(seen)
            out.append(f"| `{f.name}` | {_cell(unit)} | {_cell(shown)} | {_cell(source)} | {_cell(meaning)} |")
        out.append("")
    return "\n".join(out)


def docs_text(current: str) -> str:
    """docs/parameters.md with its generated part (below MARKER) rebuilt; the hand-written introduction kept."""
    if MARKER not in current:
        raise ValueError(f"{DOC} has no line {MARKER!r}: the generated part starts there")
    return current.split(MARKER)[0] + MARKER + "\n\n" + docs_tables()


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(prog="python -m laeutils.core.params", description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    use = sub.add_parser("use", help="write params.yaml for a profile")
    use.add_argument("profile", choices=PROFILES)
    use.add_argument("--out", default=None, help="target file (default: params.yaml at the project root)")
    chk = sub.add_parser("check", help="validate params.yaml")
    chk.add_argument("path", nargs="?", default=None)
    doc = sub.add_parser("docs", help=f"regenerate the tables of {DOC} from laeutils/core/settings/")
    doc.add_argument("--check", action="store_true", help="only say whether the committed file is up to date")
    args = ap.parse_args(argv)
    if args.cmd == "docs":
        path = project_root() / DOC
        text = docs_text(path.read_text())
        if args.check:
            if text != path.read_text():
                raise SystemExit(f"{DOC} is out of date: run `python -m laeutils.core.params docs`")
            print(f"{DOC} is up to date")
        else:
            atomic_write_text(path, text)
            print(f"wrote {DOC}")
        return
    if args.cmd == "use":
        params = resolve_profile(args.profile)
        out = Path(args.out) if args.out else project_root() / "params.yaml"
        atomic_write_text(out, dump(params))
        print(f"wrote {rel(out)} for profile '{args.profile}'")
    else:
        p = load(args.path)
        print(f"ok: profile '{p['profile']}' parameters are valid")


if __name__ == "__main__":
    main()
