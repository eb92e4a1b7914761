"""Parameters: one schema, three profiles, strict validation.

`params.yaml` (what DVC tracks and `dvc exp run -S key=value` edits) holds the
resolved parameters of the active profile. `profiles.yaml` defines the profiles as
overrides of the paper's settings (Table I):

    python -m laeutils.params use smoke      # rewrite params.yaml for the smoke profile
    python -m laeutils.params check          # validate params.yaml

Every value is validated on load: an unknown key, a wrong type or an out-of-range
value raises `ParamError` naming the key, its value and what is allowed.
"""
from __future__ import annotations

import argparse
import copy
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import yaml

from laeutils.io import atomic_write_text
from laeutils.paths import project_root, rel

PROFILES = ("smoke", "cpu", "paper")
FORMATION_NAMES = ("quadrants", "centre", "corners")  # laeutils.planning.env.FORMATIONS (kept import-free here)
PLANNERS = ("madp", "cnn_attention", "cnn")          # laeutils.planning.maddpg.PLANNERS
DEVICES = ("auto", "cpu", "cuda")                    # laeutils.device.DEVICES
PRECISIONS = ("fp32", "bf16")                        # laeutils.device.PRECISIONS
REWARD_RECONSTRUCTORS = ("stage1", "tuned", "tps", "kriging")  # laeutils.planning.rewards (the one list)
ABLATION_YARDSTICKS = ("random", "greedy", "static", "oracle", "floor")  # laeutils.planning.ablations.SLUGS


class ParamError(ValueError):
    """A parameter is unknown, of the wrong type, or out of range."""


@dataclass(frozen=True)
class Spec:
    kind: str  # "int", "float", "bool", "str", "range_int", "range_float", "list_int"
    check: Callable[[Any], bool] = lambda v: True
    allowed: str = "any value"


def _pos(v):
    return v > 0


def _nonneg(v):
    return v >= 0


def _unit_open_closed(v):
    return 0 < v <= 1


def _unit_open(v):
    return 0 <= v < 1


def _range(check=lambda a, b: True):
    return lambda v: v[0] <= v[1] and check(v[0], v[1])


# The optimiser settings every trained model shares (laeutils.reconstruction.training.TrainConfig).
_TRAINING = {
    "epochs": Spec("int", _pos, "an integer >= 1"),
    "batch_size": Spec("int", _pos, "an integer >= 1"),
    "lr": Spec("float", _pos, "a positive learning rate"),
    "weight_decay": Spec("float", _nonneg, "a number >= 0"),
    "warmup_epochs": Spec("int", _nonneg, "an integer >= 0, < epochs"),
    "checkpoint_every": Spec("int", _pos, "an integer >= 1 (epochs)"),
    "seed": Spec("int", _nonneg, "an integer >= 0"),
    "precision": Spec("str", lambda v: v in PRECISIONS, f"one of {list(PRECISIONS)} (bf16: torch.autocast per forward)"),
}

# section -> key -> Spec. Units in the key names: _m metres, _s seconds, _db dB, _hz Hz.
SCHEMA: dict[str, dict[str, Spec]] = {
    "run": {
        "threads": Spec("int", _pos, "an integer >= 1"),
        "device": Spec("str", lambda v: v in DEVICES, f"one of {list(DEVICES)} (auto: cuda when torch sees a GPU)"),
    },
    "grid": {
        "area_m": Spec("float", _pos, "a positive length in m"),
        "cell_m": Spec("float", _pos, "a positive length in m that divides area_m"),
    },
    "channel": {
        "h_sensor_m": Spec("float", _pos, "a positive height in m"),
        "frequency_hz": Spec("float", _pos, "a positive frequency in Hz"),
        "d0_m": Spec("float", _pos, "a positive reference distance in m"),
        "n_los": Spec("float", _pos, "a positive path-loss exponent"),
        "n_nlos": Spec("float", _pos, "a positive path-loss exponent"),
        "a_los": Spec("float", _pos, "a positive number"),
        "b_los": Spec("float", _pos, "a positive number (per degree)"),
        "ue_tx_power_dbm": Spec("float", allowed="a power in dBm"),
        "sigma_nlos_db": Spec("float", _nonneg, "a standard deviation in dB, >= 0"),
        "d_corr_m": Spec("float", _pos, "a positive decorrelation distance in m"),
    },
    "mobility": {
        "n_ues": Spec("range_int", _range(lambda a, b: a >= 1), "[N_min, N_max] with 1 <= N_min <= N_max"),
        "speed_mps": Spec("range_float", _range(lambda a, b: a > 0), "[v_min, v_max] in m/s with 0 < v_min <= v_max"),
        "road_width_m": Spec("float", _pos, "a positive width in m, smaller than area_m"),
        "turn_prob": Spec("float", lambda v: 0 <= v <= 1, "a probability in [0, 1]"),
        "frame_interval_s": Spec("float", _pos, "a positive duration in s"),
    },
    "dataset": {
        "seed": Spec("int", _nonneg, "an integer >= 0"),
        "train_episodes": Spec("int", _pos, "an integer >= 1"),
        "test_episodes": Spec("int", _pos, "an integer >= 1"),
        "slots_per_episode": Spec("int", _pos, "an integer >= 1 (n_T)"),
        "frames_per_slot": Spec("int", _pos, "an integer >= 1 (T_i)"),
    },
    "recmae": {
        "patch_size": Spec("list_int", lambda v: len(v) == 3 and all(p >= 1 for p in v),
                           "[P_t, P_h, P_w], three integers >= 1"),
        "embed_dim": Spec("int", _pos, "an integer >= 1, divisible by heads and even"),
        "encoder_layers": Spec("int", _pos, "an integer >= 1 (L_e)"),
        "decoder_layers": Spec("int", _pos, "an integer >= 1 (L_d)"),
        "heads": Spec("int", _pos, "an integer >= 1"),
        "mlp_ratio": Spec("float", _pos, "a positive number"),
        "r_patch": Spec("float", _unit_open, "a ratio in [0, 1)"),
        "r_patch_inference": Spec("float", _unit_open, "a ratio in [0, 1)"),
        "patch_draws": Spec("int", _pos, "an integer >= 1 (inference patch-mask draws shared by every slot, averaged)"),
        "train_sensing_ratio": Spec("float", _unit_open_closed, "a ratio in (0, 1]"),
        **_TRAINING,
    },
    "recmae_tps": {  # beyond the paper: RecMAE on a thin-plate-spline prior (architecture: the recmae section)
        "train_sensing_ratios": Spec("list_float", lambda v: len(v) >= 1 and all(0 < r <= 1 for r in v),
                                     "a non-empty list of ratios in (0, 1] (one drawn per training batch)"),
        "r_patch": Spec("float", _unit_open, "a ratio in [0, 1)"),
        "r_patch_inference": Spec("float", _unit_open, "a ratio in [0, 1)"),
        "patch_draws": Spec("int", _pos, "an integer >= 1 (inference patch-mask draws shared by every slot, averaged)"),
        **_TRAINING,
    },
    "ae": {
        "width": Spec("int", _pos, "an integer >= 1 (channels of the first level)"),
        "latent": Spec("int", _pos, "an integer >= 1 (bottleneck channels)"),
        **_TRAINING,
    },
    "recmae_scaling": {  # beyond the paper: test MSE against training epochs (notebook 11, a stage of its own)
        "embed_dims": Spec("list_int", lambda v: len(v) >= 1 and all(d >= 2 for d in v),
                           "a non-empty list of widths D >= 2 (each even and divisible by recmae.heads)"),
        "epochs": Spec("list_int", lambda v: len(v) >= 2 and all(e >= 1 for e in v),
                       "a list of at least two training budgets >= 1 epoch (one run each)"),
        "warmup_fraction": Spec("float", _unit_open, "a share of each run's epochs in [0, 1) (at least one epoch)"),
        "fit_from_epochs": Spec("int", _pos,
                                "an integer >= 1: the power law is fitted on the budgets of at least this many epochs"),
        "extrapolate_to": Spec("int", _pos, "an integer >= 1 (epochs; the paper trains 2000)"),
        "long_run_epochs": Spec("opt_int", lambda v: v is None or v >= 2,
                                "an integer >= 2 (epochs of one longer run of the recmae section's width by the study's "
                                "recipe, a held-out test of the fit), or null for none"),
        "long_run_snapshots": Spec("list_int", lambda v: all(e >= 1 for e in v),
                                   "a list of epochs >= 1 (possibly empty) at which the long run's weights are also "
                                   "evaluated, each below long_run_epochs"),
        "seed": Spec("int", _nonneg, "an integer >= 0"),
    },
    "training_seeds": {  # beyond the paper: the spread over training seeds of RecMAE, RecMAE-TPS, AE (notebook 12)
        "seeds": Spec("list_int", lambda v: len(v) >= 1 and all(s >= 0 for s in v),
                      "a non-empty list of integers >= 0 (trained beside each section's own seed)"),
    },
    "planning_rec": {
        **_TRAINING,
        "spacings": Spec("list_opt_int", lambda v: len(v) >= 1 and all(x is None or x >= 1 for x in v),
                         "a non-empty list of static spacings in cells (integers >= 1, or null for none)"),
        "n_uavs": Spec("range_int", _range(lambda a, b: a >= 0), "[min, max] UAVs with 0 <= min <= max"),
    },
    "planning": {
        "n_uavs": Spec("int", _pos, "an integer >= 1 (M_d)"),
        "static_spacing": Spec("opt_int", lambda v: v is None or v >= 1, "an integer >= 1 (cells), or null for none"),
        "init_positions": Spec("formation", allowed="'quadrants', 'centre', 'corners' (laeutils.planning.env.FORMATIONS) "
                               "or a list of n_uavs [row, col] cells"),
        "max_move": Spec("int", _pos, "an integer >= 1 (cells per axis per slot)"),
        "uav_footprint": Spec("int", lambda v: v >= 1 and v % 2 == 1, "an odd integer >= 1 (cells)"),
        "static_footprint": Spec("int", lambda v: v >= 1 and v % 2 == 1, "an odd integer >= 1 (cells)"),
        "history": Spec("int", _pos, "an integer >= 1 (slots K in the observations)"),
        "reward_offset": Spec("float", allowed="a number (reward = offset - MSE)"),
        "reward_reconstructor": Spec("str", lambda v: v in REWARD_RECONSTRUCTORS,
                                     f"one of {list(REWARD_RECONSTRUCTORS)} (stage1: the Table II RecMAE)"),
        "rewards": Spec("list_str", lambda v: "stage1" in v and len(set(v)) == len(v) and all(
            x in REWARD_RECONSTRUCTORS for x in v), f"a list without repeats of {list(REWARD_RECONSTRUCTORS)} holding "
            "stage1 (the paper's): the reward reconstructors every planner and yardstick is evaluated under"),
        "reward_r_patch": Spec("float", _unit_open, "a ratio in [0, 1): the RecMAE rewards' inference patch mask "
                               "(0: none, deterministic)"),
        "reward_patch_draws": Spec("int", _pos, "an integer >= 1: shared inference patch-mask draws averaged by the "
                                   "RecMAE rewards"),
        "repeats": Spec("int", _pos, "an integer >= 1"),
        "seed": Spec("int", _nonneg, "an integer >= 0"),
        "floor_candidate_step": Spec("int", _pos, "an integer >= 1 (cells between the placement floor's candidates)"),
        "floor_refine_radius": Spec("int", _nonneg, "an integer >= 0 (cells each UAV may move per refinement step)"),
        "floor_refine_sweeps": Spec("int", _nonneg, "an integer >= 0 (coordinate-descent sweeps over the UAVs)"),
        "open_loop_episodes": Spec("int", _nonneg, "an integer >= 0 (training episodes the open-loop yardstick is "
                                   "searched on; 0: no open-loop yardstick)"),
    },
    "planner_training": {  # laeutils.planning.maddpg.MADDPGConfig (the run's planner and seed come from planner_runs)
        "episodes": Spec("int", _pos, "an integer >= 1 (training episodes)"),
        "n_envs": Spec("int", _pos, "an integer >= 1 (episodes stepped together)"),
        "gamma": Spec("float", _unit_open_closed, "a discount in (0, 1]"),
        "tau": Spec("float", _unit_open_closed, "a soft-update rate in (0, 1]"),
        "lr_actor": Spec("float", _pos, "a positive learning rate"),
        "lr_critic": Spec("float", _pos, "a positive learning rate"),
        "lr_decay_from": Spec("float", _unit_open, "a fraction of the episodes in [0, 1)"),
        "explore_sigma": Spec("float", _nonneg, "a standard deviation >= 0 (actions in [-1, 1])"),
        "explore_fraction": Spec("float", _unit_open_closed, "a fraction of the episodes in (0, 1]"),
        "explore_sigma_min": Spec("float", _nonneg, "a standard deviation >= 0"),
        "batch_size": Spec("int", _pos, "an integer >= 1 (transitions per update)"),
        "buffer_size": Spec("int", _pos, "an integer >= 1 (transitions)"),
        "updates_per_step": Spec("int", _pos, "an integer >= 1"),
        "learning_starts": Spec("int", _nonneg, "an integer >= 0 (transitions), at most buffer_size"),
        "reward_scale": Spec("float", _pos, "a positive factor"),
        "pool": Spec("int", _pos, "an integer >= 1 dividing the grid (cells)"),
        "width": Spec("int", _pos, "an integer >= 1 (channels)"),
        "dim": Spec("int", lambda v: v >= 2 and v % 2 == 0, "an even integer >= 2 (state feature width D)"),
        "hidden": Spec("int", _pos, "an integer >= 1"),
        "diffusion_steps": Spec("int", _pos, "an integer >= 1 (T)"),
        "bc_weight": Spec("float", _nonneg, "a weight >= 0 (η; 0 = the paper's actor loss)"),
        "twin_critics": Spec("bool", allowed="true or false (TD3's two critics)"),
        "policy_delay": Spec("int", _pos, "an integer >= 1 (critic updates per actor update)"),
        "target_noise": Spec("float", _nonneg, "a standard deviation >= 0 (target policy smoothing)"),
        "target_noise_clip": Spec("float", _nonneg, "a bound >= 0 on the target noise"),
        "actor_starts": Spec("int", _nonneg, "an integer >= 0 (transitions before the actor updates)"),
        "max_grad_norm": Spec("float", _nonneg, "a norm >= 0 (0 = no clipping)"),
        "pretanh_penalty": Spec("float", _nonneg, "a weight >= 0 on the squared pre-tanh actions"),
        "pretanh_free": Spec("float", _nonneg, "a pre-tanh magnitude >= 0 below which the penalty is 0"),
        "reward_baseline": Spec("str", lambda v: v in ("static", "none"),
                                "'static' (learn from E_t^Static - E_t) or 'none' (30 - E_t)"),
        "position_inputs": Spec("bool", allowed="true or false (UAV coordinates into the actors and critics)"),
        "reward_normalise": Spec("bool", allowed="true or false (learning rewards / their warm-up std)"),
        "checkpoint_every": Spec("int", _pos, "an integer >= 1 (training iterations between resume checkpoints)"),
    },
    "ablations": {  # notebook 10: MADP vs static spacing and UAV count (runs: planner_runs entries, see run_episodes)
        "planner": Spec("str", lambda v: v in PLANNERS, f"one of {list(PLANNERS)} (the planner the ablation trains)"),
        "reward": Spec("str", lambda v: v in REWARD_RECONSTRUCTORS,
                       f"the training reward reconstructor of the ablation runs: one of {list(REWARD_RECONSTRUCTORS)}"),
        "episodes": Spec("opt_int", lambda v: v is None or v >= 1,
                         "an integer >= 1 (training episodes of the ablation runs), or null for planner_training.episodes"),
        "spacing_sweep_uavs": Spec("int", _pos, "an integer >= 1 (the UAV count the spacing sweep holds)"),
        "uav_sweep_spacing": Spec("opt_int", lambda v: v is None or v >= 1,
                                  "an integer >= 1 (cells: the static spacing the UAV-count sweep holds), or null"),
        "test_episodes": Spec("opt_int", lambda v: v is None or v >= 1,
                              "an integer >= 1 (the first N test episodes), or null for all"),
        "yardsticks": Spec("list_str", lambda v: "random" in v and len(set(v)) == len(v) and all(
            x in ABLATION_YARDSTICKS for x in v), f"a list without repeats of {list(ABLATION_YARDSTICKS)} holding "
            "random (the room's and the claims' base): the heuristics and yardsticks beside MADP per configuration"),
    },
    "planning_settings": {  # notebook 09: where planning matters (no training), one setting varied at a time
        "formations": Spec("list_str", lambda v: len(v) >= 1 and all(x in FORMATION_NAMES for x in v),
                           f"a non-empty list of formation names from {list(FORMATION_NAMES)}"),
        "max_moves": Spec("list_int", lambda v: len(v) >= 1 and all(x >= 1 for x in v),
                          "a non-empty list of integers >= 1 (cells per axis per slot)"),
        "uav_footprints": Spec("list_int", lambda v: len(v) >= 1 and all(x >= 1 and x % 2 == 1 for x in v),
                               "a non-empty list of odd integers >= 1 (cells)"),
        "oracle_moves_per_axis": Spec("int", lambda v: v >= 2,
                                      "an integer >= 2 (the one-step oracle's candidate moves per axis, spread evenly "
                                      "over ±max_move; all moves when max_move is small enough)"),
        "test_episodes": Spec("opt_int", lambda v: v is None or v >= 1,
                              "an integer >= 1 (the first N test episodes), or null for all"),
    },
    "evaluation": {
        "sensing_ratios": Spec("list_float", lambda v: len(v) >= 1 and all(0 < r <= 1 for r in v),
                               "a non-empty list of ratios in (0, 1]"),
        "mask_seeds": Spec("list_int", lambda v: len(v) >= 1 and all(s >= 0 for s in v),
                           "a non-empty list of integers >= 0"),
        "batch_size": Spec("int", _pos, "an integer >= 1"),
        "pykrige_slots": Spec("int", _pos, "an integer >= 1 (test slots for the pykrige check)"),
    },
}


# one entry of `planner_runs` (a DVC foreach stage runs notebook 07 once per entry)
RUN_SPEC: dict[str, Spec] = {
    "planner": Spec("str", lambda v: v in PLANNERS, f"one of {list(PLANNERS)}"),
    "reward": Spec("str", lambda v: v in REWARD_RECONSTRUCTORS,
                   f"the reward reconstructor: one of {list(REWARD_RECONSTRUCTORS)}"),
    "seed": Spec("int", _nonneg, "an integer >= 0"),
    "static_spacing": Spec("opt_int", lambda v: v is None or v >= 1, "an integer >= 1 (cells), or null for none"),
    "n_uavs": Spec("int", _pos, "an integer >= 1"),
    "episodes": Spec("opt_int", lambda v: v is None or v >= 1,
                     "an integer >= 1 (training episodes of this run), or null / absent for planner_training.episodes"),
}
RUN_OPTIONAL = ("episodes",)

def _type_ok(kind: str, v: Any) -> bool:
    is_int = isinstance(v, int) and not isinstance(v, bool)
    is_num = (is_int or isinstance(v, float)) and not isinstance(v, bool)
    if kind == "int":
        return is_int
    if kind == "float":
        return is_num and math.isfinite(v)
    if kind == "bool":
        return isinstance(v, bool)
    if kind == "str":
        return isinstance(v, str)
    if kind == "opt_int":
        return v is None or (isinstance(v, int) and not isinstance(v, bool))
    if kind == "list_str":
        return isinstance(v, list) and all(isinstance(x, str) for x in v)
    if kind == "list_opt_int":
        return isinstance(v, list) and all(x is None or (isinstance(x, int) and not isinstance(x, bool)) for x in v)
    if kind == "formation":
        return v in FORMATION_NAMES or (isinstance(v, list) and all(
            isinstance(q, list) and len(q) == 2 and all(isinstance(x, int) and not isinstance(x, bool) for x in q) for q in v))
    if kind in ("range_int", "list_int"):
        ok = isinstance(v, list) and all(isinstance(x, int) and not isinstance(x, bool) for x in v)
        return ok and (len(v) == 2 if kind == "range_int" else True)
    if kind in ("range_float", "list_float"):
        ok = isinstance(v, list) and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)
        return ok and (len(v) == 2 if kind == "range_float" else True)
    raise AssertionError(kind)


_KIND_WORDS = {"int": "an integer", "float": "a number", "bool": "true or false", "str": "a string",
               "range_int": "a list of two integers", "range_float": "a list of two numbers",
               "list_int": "a list of integers", "list_float": "a list of numbers", "opt_int": "an integer or null",
               "list_opt_int": "a list of integers or nulls", "list_str": "a list of strings",
               "formation": "a formation name or a list of [row, col] pairs"}


def _fail(key: str, value: Any, allowed: str) -> None:
    raise ParamError(f"parameter '{key}' = {value!r} is not allowed: expected {allowed}")


def check_values(section: str, values: dict) -> None:
    """Check `values` (keys of `section`, any subset) against SCHEMA: the one set of rules, shared by the
    parameter files and the config dataclasses built directly (MADDPGConfig). Raises ParamError."""
    for key, v in values.items():
        spec = SCHEMA[section][key]
        if not _type_ok(spec.kind, v):
            _fail(f"{section}.{key}", v, f"{_KIND_WORDS[spec.kind]}, {spec.allowed}")
        if not spec.check(v):
            _fail(f"{section}.{key}", v, spec.allowed)


def check_planner_training(values: dict) -> None:
    """The cross-key rules of `planner_training`, shared by the parameter files (validate) and MADDPGConfig built
    directly: a warm-up threshold the replay buffer can reach (it never holds more than buffer_size
    transitions, so a larger threshold would leave the actor or critics untrained, silently)."""
    for key in ("learning_starts", "actor_starts"):
        if values[key] > values["buffer_size"]:
            _fail(f"planner_training.{key}", values[key],
                  f"at most planner_training.buffer_size = {values['buffer_size']} transitions (the replay buffer never "
                  "holds more, so the updates would never start)")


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
                _fail("profile", value, f"one of {list(PROFILES)}")
            continue
        if section == "planner_runs":
            _validate_runs(value)
            continue
        if section not in SCHEMA:
            _fail(section, value, f"a known section: {sorted(SCHEMA) + ['planner_runs', 'profile']}")
        if not isinstance(value, dict):
            _fail(section, value, "a mapping of parameters")
        for key, v in value.items():
            if key not in SCHEMA[section]:
                _fail(f"{section}.{key}", v, f"a known key of '{section}': {sorted(SCHEMA[section])}")
        check_values(section, value)
    if "planner_runs" not in params:
        raise ParamError("parameter section 'planner_runs' is missing")
    for section, keys in SCHEMA.items():
        for key in keys:
            if key not in params.get(section, {}):
                raise ParamError(f"parameter '{section}.{key}' is missing")
    _check_cross(params)
    return params


def _check_cross(p: dict) -> None:
    g, rm = p["grid"], p["recmae"]
    n_cells = p["grid"]["area_m"] / p["grid"]["cell_m"]
    if abs(n_cells - round(n_cells)) > 1e-9:
        _fail("grid.cell_m", g["cell_m"], f"a cell size that divides grid.area_m = {g['area_m']}")
    if p["mobility"]["road_width_m"] >= g["area_m"]:
        _fail("mobility.road_width_m", p["mobility"]["road_width_m"], f"a width < grid.area_m = {g['area_m']}")
    h = w = int(round(n_cells))
    t = p["dataset"]["frames_per_slot"]
    pt, ph, pw = rm["patch_size"]
    for name, size, patch in (("frames_per_slot T", t, pt), ("grid height H", h, ph), ("grid width W", w, pw)):
        if size % patch:
            _fail("recmae.patch_size", rm["patch_size"], f"patch sizes dividing the {name} = {size}")
    if rm["embed_dim"] % rm["heads"] or rm["embed_dim"] % 2:
        _fail("recmae.embed_dim", rm["embed_dim"], f"an even width divisible by recmae.heads = {rm['heads']}")
    pl = p["planning"]
    _check_formation("planning.init_positions", pl["init_positions"], pl["n_uavs"], h, w)
    for name, run in p["planner_runs"].items():
        _check_formation(f"planner_runs.{name}.n_uavs", pl["init_positions"], run["n_uavs"], h, w)
        if run["static_spacing"] is not None and run["static_spacing"] > h:
            _fail(f"planner_runs.{name}.static_spacing", run["static_spacing"], f"at most {h} cells")
    _check_runs_distinct(p)
    ps = p["planning_settings"]
    for key in ("formations", "max_moves", "uav_footprints"):
        if len(set(ps[key])) != len(ps[key]):
            _fail(f"planning_settings.{key}", ps[key], "a list without repeated values")
    for v in ps["max_moves"]:
        if v > h - 1:
            _fail("planning_settings.max_moves", ps["max_moves"], f"moves of at most {h - 1} cells")
    for f in ps["formations"]:
        _check_formation("planning_settings.formations", f, pl["n_uavs"], h, w)
    ab = p["ablations"]
    _check_formation("ablations.spacing_sweep_uavs", pl["init_positions"], ab["spacing_sweep_uavs"], h, w)
    if ab["reward"] not in pl["rewards"]:
        _fail("planning.rewards", pl["rewards"], f"a list that holds ablations.reward = {ab['reward']!r} "
              "(notebook 10's claims compare its runs under the reward they were trained on)")
    for key in ("test_episodes",):
        for sec in ("ablations", "planning_settings"):
            v = p[sec][key]
            if v is not None and v > p["dataset"]["test_episodes"]:
                _fail(f"{sec}.{key}", v, f"at most dataset.test_episodes = {p['dataset']['test_episodes']}")
    pt_ = p["planner_training"]
    check_planner_training(pt_)
    if h % pt_["pool"] or w % pt_["pool"]:
        _fail("planner_training.pool", pt_["pool"], f"a factor dividing the {h} x {w} grid")
    n_tokens = (t // pt) * (h // ph) * (w // pw)
    for sec, key in (("recmae", "r_patch"), ("recmae", "r_patch_inference"), ("recmae_tps", "r_patch"),
                     ("recmae_tps", "r_patch_inference"), ("planning", "reward_r_patch")):
        if n_tokens - int(round(p[sec][key] * n_tokens)) < 1:
            _fail(f"{sec}.{key}", p[sec][key], f"a ratio that leaves at least one of the {n_tokens} tokens visible")
    for key, values in (("evaluation.sensing_ratios", p["evaluation"]["sensing_ratios"]),
                        ("evaluation.mask_seeds", p["evaluation"]["mask_seeds"]),
                        ("planning_rec.spacings", p["planning_rec"]["spacings"])):
        if len(set(values)) != len(values):
            _fail(key, values, "a list without repeated values")
    for key, bound in (("static_spacing", h), ("max_move", h - 1), ("uav_footprint", h), ("static_footprint", h),
                       ("history", p["dataset"]["slots_per_episode"])):
        v = pl[key]
        if v is not None and v > bound:
            _fail(f"planning.{key}", v, f"at most {bound} on a {h} x {w} grid with {p['dataset']['slots_per_episode']} slots")
    if p["dataset"]["slots_per_episode"] < 2:
        _fail("dataset.slots_per_episode", p["dataset"]["slots_per_episode"], "at least 2 (planning moves between slots)")
    sc = p["recmae_scaling"]
    for key in ("embed_dims", "epochs"):
        if len(set(sc[key])) != len(sc[key]):
            _fail(f"recmae_scaling.{key}", sc[key], "a list without repeated values")
    for d in sc["embed_dims"]:
        if d % rm["heads"] or d % 2:
            _fail("recmae_scaling.embed_dims", sc["embed_dims"], f"even widths divisible by recmae.heads = {rm['heads']}")
    if sum(e >= sc["fit_from_epochs"] for e in sc["epochs"]) < 2:
        _fail("recmae_scaling.fit_from_epochs", sc["fit_from_epochs"],
              f"at most the second largest of recmae_scaling.epochs = {sc['epochs']} (a power law needs two budgets)")
    long, snaps = sc["long_run_epochs"], sc["long_run_snapshots"]
    if len(set(snaps)) != len(snaps) or any(e >= (long or 0) for e in snaps):
        _fail("recmae_scaling.long_run_snapshots", snaps, f"distinct epochs below recmae_scaling.long_run_epochs = {long}")
    seeds = p["training_seeds"]["seeds"]
    if len(set(seeds)) != len(seeds):
        _fail("training_seeds.seeds", seeds, "a list without repeated values")
    for sec in ("recmae", "recmae_tps", "ae"):
        if p[sec]["seed"] in seeds:
            _fail("training_seeds.seeds", seeds, f"seeds other than {sec}.seed = {p[sec]['seed']} (that run is the main stage's)")
    for sec in ("recmae", "recmae_tps", "ae", "planning_rec"):
        if p[sec]["warmup_epochs"] >= p[sec]["epochs"]:
            _fail(f"{sec}.warmup_epochs", p[sec]["warmup_epochs"], f"fewer than {sec}.epochs = {p[sec]['epochs']}")
    if h % 8 or w % 8:
        _fail("grid.cell_m", g["cell_m"], f"a grid of H = W divisible by 8 (the AE pools three times), got {h}")


def _check_formation(key: str, spec, n_uavs: int, h: int, w: int) -> None:
    if isinstance(spec, str):
        if spec == "centre" and n_uavs > 16:
            _fail(key, n_uavs, "at most 16 UAVs with planning.init_positions = 'centre'")
        if spec in ("quadrants", "corners") and n_uavs > 4:
            _fail(key, n_uavs, f"at most 4 UAVs with planning.init_positions = {spec!r} (or give the cells as a list)")
    elif len(spec) != n_uavs or any(not (0 <= r < h and 0 <= c < w) for r, c in spec):
        _fail("planning.init_positions", spec, f"{n_uavs} [row, col] cells inside the {h} x {w} grid (for {key})")


def _validate_runs(runs) -> None:
    """planner_runs: run name -> {planner, reward, seed, static_spacing, n_uavs[, episodes]}; names are DVC stage keys."""
    if not isinstance(runs, dict) or not runs:
        _fail("planner_runs", runs, "a non-empty mapping of run name -> {planner, reward, seed, static_spacing, n_uavs}")
    required = set(RUN_SPEC) - set(RUN_OPTIONAL)
    for name, run in runs.items():
        if not isinstance(name, str) or not name.replace("-", "").replace("_", "").isalnum():
            _fail("planner_runs", name, "run names of letters, digits, '-' and '_' (they name DVC stages and folders)")
        if not isinstance(run, dict) or not required <= set(run) <= set(RUN_SPEC):
            _fail(f"planner_runs.{name}", run, f"a mapping with the keys {sorted(required)} and optionally "
                  f"{list(RUN_OPTIONAL)}")
        for key, spec in RUN_SPEC.items():
            if key in run and (not _type_ok(spec.kind, run[key]) or not spec.check(run[key])):
                _fail(f"planner_runs.{name}.{key}", run[key], f"{_KIND_WORDS[spec.kind]}, {spec.allowed}")


def run_episodes(params: dict, run: dict) -> int:
    """Training episodes of a `planner_runs` entry: its own `episodes`, else planner_training.episodes."""
    return run.get("episodes") or params["planner_training"]["episodes"]


def _check_runs_distinct(p: dict) -> None:
    seen = {}
    for name, run in p["planner_runs"].items():
        sig = tuple(sorted({**run, "episodes": run_episodes(p, run)}.items(), key=lambda kv: kv[0]))
        if sig in seen:
            _fail(f"planner_runs.{name}", run, f"a configuration not already run as planner_runs.{seen[sig]}")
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
                _fail(key, v, f"a run of the base profile to drop (null drops a run): one of {list(out)}")
            del out[k]
            continue
        if k not in out and not where.startswith("planner_runs."):
            _fail(key, v, "a key that exists in the paper base profile")
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = deep_merge(out[k], v, key + ".")
        else:
            out[k] = copy.deepcopy(v)
    return out


def resolve_profile(profile: str, profiles_path: str | Path | None = None) -> dict:
    """The full, validated parameters of `profile` (smoke, cpu or paper) from profiles.yaml."""
    if profile not in PROFILES:
        _fail("profile", profile, f"one of {list(PROFILES)}")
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
    header = ("# Resolved parameters of the active profile; generated by `python -m laeutils.params use "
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


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(prog="python -m laeutils.params", description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    use = sub.add_parser("use", help="write params.yaml for a profile")
    use.add_argument("profile", choices=PROFILES)
    use.add_argument("--out", default=None, help="target file (default: params.yaml at the project root)")
    chk = sub.add_parser("check", help="validate params.yaml")
    chk.add_argument("path", nargs="?", default=None)
    args = ap.parse_args(argv)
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
