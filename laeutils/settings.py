"""The parameter sections: each setting's type, rule, unit, source and meaning in one place.

One frozen dataclass per section of `params.yaml` (`Grid`, `Channel`, …, `PlannerTraining`, `PlannerRun` for an
entry of `planner_runs`). A field's annotation is its type; its `setting(...)` metadata holds the rule, the words
for what is allowed, the unit, where the value comes from (the paper or ours) and its meaning. From these come the
checks of `laeutils.params.validate`, the config objects the code builds directly (`TrainConfig` is `Training`,
`MADDPGConfig` extends `PlannerLearning`) and docs/parameters.md (`python -m laeutils.params docs`). The values
themselves live in profiles.yaml only: no field has a default, except an optional key of a planner run.

Building a section checks it: a value of the wrong type or out of range raises `ParamError` naming
'section.key', the value and what is allowed; rules between keys of one section are its `rules()`, rules across
sections are `laeutils.params`'s.
"""
import math
from dataclasses import MISSING, dataclass, field, fields
from functools import cache
from types import NoneType, UnionType
from typing import Any, Callable, ClassVar, Union, get_args, get_origin, get_type_hints

FORMATION_NAMES = ("quadrants", "centre", "corners")  # laeutils.planning.env.FORMATIONS (kept import-free here)
PLANNERS = ("madp", "cnn_attention", "cnn")          # laeutils.planning.runs.PLANNERS
DEVICES = ("auto", "cpu", "cuda")                    # laeutils.device.DEVICES
PRECISIONS = ("fp32", "bf16")                        # laeutils.device.PRECISIONS
REWARD_RECONSTRUCTORS = ("stage1", "tuned", "tps", "kriging")  # laeutils.planning.rewards (the one list)
ABLATION_YARDSTICKS = ("random", "greedy", "static", "oracle", "floor")  # laeutils.planning.ablations.SLUGS


class ParamError(ValueError):
    """A parameter is unknown, of the wrong type, or out of range."""


def fail(key: str, value: Any, allowed: str) -> None:
    """Raise the one message shape: parameter 'section.key' = value is not allowed: expected …"""
    raise ParamError(f"parameter '{key}' = {value!r} is not allowed: expected {allowed}")


# --- rules: a value of the field's type -> allowed? ------------------------------------------------------------------
def positive(v) -> bool:
    return v > 0


def nonneg(v) -> bool:
    return v >= 0


def ratio(v) -> bool:
    """In (0, 1]."""
    return 0 < v <= 1


def share(v) -> bool:
    """In [0, 1)."""
    return 0 <= v < 1


def probability(v) -> bool:
    return 0 <= v <= 1


def odd(v) -> bool:
    return v >= 1 and v % 2 == 1


def even(v) -> bool:
    return v >= 2 and v % 2 == 0


def at_least(n) -> Callable:
    return lambda v: v >= n


def one_of(names) -> Callable:
    return lambda v: v in names


def optional(rule) -> Callable:
    """null, or a value `rule` allows."""
    return lambda v: v is None or rule(v)


def each(rule, at_least_n: int = 1, length: int | None = None) -> Callable:
    """A list of at least `at_least_n` (or exactly `length`) values, each allowed by `rule`."""
    return lambda v: (len(v) == length if length is not None else len(v) >= at_least_n) and all(rule(x) for x in v)


def ordered(rule) -> Callable:
    """[low, high] with low <= high and `rule` allowing low."""
    return lambda v: v[0] <= v[1] and rule(v[0])


def distinct_holding(names, required: str) -> Callable:
    """A list of `names` without repeats that holds `required`."""
    return lambda v: required in v and len(set(v)) == len(v) and all(x in names for x in v)


def formation(v) -> bool:
    """A formation name, or any list of [row, col] cells (their count and range: laeutils.params)."""
    return not isinstance(v, str) or v in FORMATION_NAMES


def setting(rule: Callable | None, allowed: str, unit: str, source: str, doc: str, default=MISSING):
    """A section field: `rule` (None: any value of the type), the words for what is allowed (in the error
    message), its unit ('–' for none), its source ('paper', 'ours', …) and its meaning (docs/parameters.md)."""
    return field(default=default, metadata={"rule": rule, "allowed": allowed, "unit": unit, "source": source, "doc": doc})


# --- types: the field's annotation is the check ---------------------------------------------------------------------
def conforms(value, tp) -> bool:
    """Is `value` (as YAML gives it) of type `tp`: int (not bool), float (finite; an int is fine), bool, str, None,
    list[X], tuple[X, Y] (a list of that length) and unions of them."""
    origin, args = get_origin(tp), get_args(tp)
    if origin in (Union, UnionType):
        return any(conforms(value, a) for a in args)
    if origin is list:
        return isinstance(value, list) and all(conforms(x, args[0]) for x in value)
    if origin is tuple:
        return isinstance(value, (list, tuple)) and len(value) == len(args) and all(map(conforms, value, args))
    if tp is NoneType:
        return value is None
    if tp is bool or tp is str:
        return isinstance(value, tp)
    if isinstance(value, bool):
        return False
    if tp is int:
        return isinstance(value, int)
    if tp is float:
        return isinstance(value, (int, float)) and math.isfinite(value)
    raise TypeError(f"no check for the annotation {tp!r}")


_SINGULAR = {int: "an integer", float: "a number", bool: "true or false", str: "a string", NoneType: "null"}
_PLURAL = {int: "integers", float: "numbers", bool: "booleans", str: "strings", NoneType: "nulls"}
_COUNT = {2: "two", 3: "three"}


def type_words(tp, plural: bool = False) -> str:
    """`tp` in words: 'an integer or null', 'a list of two numbers', 'a list of integers or nulls'."""
    origin, args = get_origin(tp), get_args(tp)
    if origin in (Union, UnionType):
        return " or ".join(type_words(a, plural) for a in args)
    if origin is list:
        return ("lists" if plural else "a list") + " of " + type_words(args[0], plural=True)
    if origin is tuple:
        return ("lists" if plural else "a list") + f" of {_COUNT.get(len(args), len(args))} " + type_words(args[0], True)
    return (_PLURAL if plural else _SINGULAR)[tp]


@cache
def hints(cls) -> dict:
    """The resolved annotations of a section's fields."""
    return get_type_hints(cls)


@dataclass(frozen=True, kw_only=True)
class Section:
    """A section of the parameters: built from its keys (keyword-only), checked on construction."""

    name: ClassVar[str] = ""
    """the section's key in params.yaml (and in the error messages)"""
    title: ClassVar[str] = ""
    """what docs/parameters.md adds to the section's heading"""
    notes: ClassVar[dict] = {}
    """key -> (unit, source, meaning) where this section documents an inherited key in its own words"""

    def __post_init__(self):
        types = hints(type(self))
        for f in fields(self):
            check(f"{self.name}.{f.name}", getattr(self, f.name), types[f.name], f.metadata)
        self.rules()

    def rules(self) -> None:
        """The rules between keys of this section (raise ParamError); rules across sections: laeutils.params."""

    @classmethod
    def of(cls, values: dict, **extra):
        """The section from a params.yaml mapping (only this class's keys taken), `extra` keys added or replaced."""
        names = {f.name for f in fields(cls)}
        return cls(**{**{k: v for k, v in values.items() if k in names}, **extra})


def check(key: str, value, tp, meta) -> None:
    """`value` of the field at 'section.key': its type (from the annotation), then its rule."""
    if not conforms(value, tp):
        fail(key, value, f"{type_words(tp)}, {meta['allowed']}")
    if meta.get("rule") is not None and not meta["rule"](value):
        fail(key, value, meta["allowed"])


section = dataclass(frozen=True, kw_only=True)


@section
class Training(Section):
    """The optimiser settings every trained model shares (laeutils.reconstruction.training.TrainConfig)."""

    name: ClassVar[str] = 'training'

    epochs: int = setting(positive, 'an integer >= 1', 'epochs', 'ours', 'training epochs')
    batch_size: int = setting(positive, 'an integer >= 1', 'slots', 'ours', 'mini-batch size')
    lr: float = setting(positive, 'a positive learning rate', '–', 'ours', 'AdamW peak learning rate')
    weight_decay: float = setting(nonneg, 'a number >= 0', '–', 'ours', 'AdamW weight decay')
    warmup_epochs: int = setting(
        nonneg, 'an integer >= 0, < epochs',
        'epochs', 'ours',
        'linear warm-up before cosine decay')
    checkpoint_every: int = setting(positive, 'an integer >= 1 (epochs)', 'epochs', 'ours', 'checkpoint interval')
    seed: int = setting(nonneg, 'an integer >= 0', '–', 'ours', 'model initialisation and training masks')
    precision: str = setting(
        one_of(PRECISIONS), f"one of {list(PRECISIONS)} (bf16: torch.autocast per forward)",
        '–', 'ours',
        '`fp32`, or `bf16`: torch.autocast(bf16) around every forward call (mixed precision; the weights, optimiser '
        'and loss stay fp32). cpu: fp32, since bf16 is 0.72× as fast at D 64 on this CPU '
        '(`results/benchmarks/reconstruction_training.json`)')

    def rules(self) -> None:
        if self.warmup_epochs >= self.epochs:
            fail(f"{self.name}.warmup_epochs", self.warmup_epochs, f"fewer than {self.name}.epochs = {self.epochs}")


@section
class Run(Section):
    """Where and with how many threads the notebooks compute."""

    name: ClassVar[str] = 'run'

    threads: int = setting(
        positive, 'an integer >= 1',
        '–', 'ours',
        'CPU threads for numpy (BLAS, FFT workers) and torch, set in every notebook; the environment variable '
        '`LAE_THREADS` overrides it without rerunning any stage (parallel workers: `LAE_THREADS=1 dvc queue start -j '
        '2`)')
    device: str = setting(
        one_of(DEVICES), f"one of {list(DEVICES)} (auto: cuda when torch sees a GPU)",
        '–', 'ours',
        'where the learned reconstructors (RecMAE, RecMAE-TPS, AE) train and infer: `auto` (a GPU when torch sees '
        'one, else the CPU), `cpu` or `cuda` (an error without a GPU). Data, masks and random draws stay on the CPU, '
        "so the masks are the same on any device; the planners' small networks stay on the CPU. The environment "
        'variable `LAE_DEVICE` overrides it without rerunning any stage. The cpu profile pins `cpu`: its committed '
        'numbers are CPU runs. Not yet run on a GPU by us (no GPU was lent)')


@section
class Grid(Section):
    """The simulated area: a square of grid.area_m with cells of grid.cell_m."""

    name: ClassVar[str] = 'grid'

    area_m: float = setting(positive, 'a positive length in m', 'm', 'paper', 'side of the square area X')
    cell_m: float = setting(
        positive, 'a positive length in m that divides area_m',
        'm', 'paper',
        'Δx = Δy; H = W = area_m / cell_m = 64 cells')


@section
class Channel(Section):
    """The UE-to-sensor channel: log-distance path loss with a LoS probability and shadowing."""

    name: ClassVar[str] = 'channel'
    title: ClassVar[str] = '(Section III-B)'

    h_sensor_m: float = setting(positive, 'a positive height in m', 'm', 'paper', 'sensor altitude h_sensor')
    frequency_hz: float = setting(positive, 'a positive frequency in Hz', 'Hz', 'paper', 'carrier f; λ = c/f')
    d0_m: float = setting(
        positive, 'a positive reference distance in m',
        'm', 'ours',
        'reference distance of PL_d0 = 20 log10(4π d0/λ) (a loss, +37.55 dB)')
    n_los: float = setting(positive, 'a positive path-loss exponent', '–', 'paper', 'path-loss exponent n_LOS')
    n_nlos: float = setting(positive, 'a positive path-loss exponent', '–', 'paper', 'path-loss exponent n_NLOS')
    a_los: float = setting(
        positive, 'a positive number',
        '–', 'paper',
        'a of P_LOS = 1/(1 + a exp(−b(θ − a))), θ the elevation angle in degrees')
    b_los: float = setting(
        positive, 'a positive number (per degree)',
        '1/deg', 'paper',
        'b of P_LOS = 1/(1 + a exp(−b(θ − a)))')
    ue_tx_power_dbm: float = setting(None, 'a power in dBm', 'dBm', 'paper', 'P_UE')
    sigma_nlos_db: float = setting(
        nonneg, 'a standard deviation in dB, >= 0',
        'dB', 'paper',
        'shadowing standard deviation σ_NLOS')
    d_corr_m: float = setting(
        positive, 'a positive decorrelation distance in m',
        'm', 'paper',
        "Gudmundson decorrelation distance (space, and along each UE's track)")


@section
class Mobility(Section):
    """The pedestrians (UEs) on the two crossing roads."""

    name: ClassVar[str] = 'mobility'

    n_ues: tuple[int, int] = setting(
        ordered(at_least(1)), '[N_min, N_max] with 1 <= N_min <= N_max',
        'UEs', 'paper',
        'N drawn uniformly per episode')
    speed_mps: tuple[float, float] = setting(
        ordered(positive), '[v_min, v_max] in m/s with 0 < v_min <= v_max',
        'm/s', 'paper',
        'walking speed, drawn once per pedestrian')
    road_width_m: float = setting(
        positive, 'a positive width in m, smaller than area_m',
        'm', 'ours',
        'width of each of the two crossing roads')
    turn_prob: float = setting(
        probability, 'a probability in [0, 1]',
        '–', 'ours',
        'probability of turning at the intersection, per approach')
    frame_interval_s: float = setting(positive, 'a positive duration in s', 's', 'ours', 'time between frames')


@section
class Dataset(Section):
    """The episodes: n_T slots of T_i frames each, drawn per split from per-episode seeds."""

    name: ClassVar[str] = 'dataset'

    seed: int = setting(
        nonneg, 'an integer >= 0',
        '–', 'ours',
        'base of the per-episode seeds SeedSequence(seed, spawn_key=(split, episode))')
    train_episodes: int = setting(
        positive, 'an integer >= 1',
        'episodes', 'paper (1000 samples)',
        'training episodes; samples = episodes × slots')
    test_episodes: int = setting(positive, 'an integer >= 1', 'episodes', 'paper (200 samples)', 'test episodes')
    slots_per_episode: int = setting(positive, 'an integer >= 1 (n_T)', 'slots', 'paper', 'n_T')
    frames_per_slot: int = setting(positive, 'an integer >= 1 (T_i)', 'frames', 'paper', 'T_i')


@section
class Recmae(Training):
    """RecMAE, the paper's reconstructor: a VideoMAE-style masked autoencoder with a dual mask."""

    name: ClassVar[str] = 'recmae'
    title: ClassVar[str] = '(Section IV-A)'
    notes: ClassVar[dict] = {
        'epochs': ('epochs', 'paper',
            'training epochs (cpu: 120 at 14 s each on 2 cores, the ~30 min budget; notebook 11 found the error '
            'still falling steeply at 48)'),
        'warmup_epochs': ('epochs', 'ours',
            "linear warm-up before cosine decay (cpu: 6 %, the scaling study's share, so Table II's run is a "
            "held-out point of notebook 11's fit)"),
    }

    patch_size: list[int] = setting(
        each(positive, length=3), '[P_t, P_h, P_w], three integers >= 1',
        'frames, cells, cells', 'paper',
        'tubelet P_t, P_h, P_w; must divide T, H, W. Smoke: 64 tokens per slot instead of 512, so every smoke '
        "reconstruction's attention is about 64× cheaper (the planning notebooks' yardsticks are mostly RecMAE "
        'reconstructions)')
    embed_dim: int = setting(
        positive, 'an integer >= 1, divisible by heads and even',
        '–', 'ours (ViT-Base width for paper)',
        'token width D')
    encoder_layers: int = setting(positive, 'an integer >= 1 (L_e)', '–', 'paper', 'L_e')
    decoder_layers: int = setting(positive, 'an integer >= 1 (L_d)', '–', 'paper', 'L_d')
    heads: int = setting(positive, 'an integer >= 1', '–', 'paper', 'attention heads h')
    mlp_ratio: float = setting(positive, 'a positive number', '–', 'ours', 'MLP hidden width / D')
    r_patch: float = setting(share, 'a ratio in [0, 1)', '–', 'paper', 'patch-mask ratio in training')
    r_patch_inference: float = setting(
        share, 'a ratio in [0, 1)',
        '–', 'paper (Algorithm 1)',
        'patch-mask ratio at inference')
    patch_draws: int = setting(
        positive, 'an integer >= 1 (inference patch-mask draws shared by every slot, averaged)',
        'draws', 'ours (Algorithm 1 draws one)',
        "inference patch masks drawn once from the reconstructor's seed and shared by every slot; the reconstruction "
        "is their mean. Shared, a slot's output depends on its own input only, never on its row in a batch (before: "
        'a mask per row)')
    train_sensing_ratio: float = setting(ratio, 'a ratio in (0, 1]', '–', 'paper', 'ρ = 1 − r_pixel in training')


@section
class RecmaeTps(Training):
    """The architecture is the `recmae` section's; the model gets the thin-plate spline of the sensed cells as a third
    input channel (and at every decoder token) and predicts the residual truth − spline
    (`laeutils/reconstruction/recmae_residual.py`). Its row in Table II stands beside the paper's RecMAE, which is
    unchanged. `epochs` in the cpu profile: 43 s per epoch on 2 cores (the spline of every training batch costs
    about as much as the model), 20 epochs ≈ 15 min: within the 30 minutes the cpu profile allows RecMAE's training
    (RecMAE itself trains for about 30 min).
    """

    name: ClassVar[str] = 'recmae_tps'
    title: ClassVar[str] = '(beyond the paper: RecMAE on a thin-plate-spline prior, notebook 04)'
    notes: ClassVar[dict] = {
        'epochs': ('epochs', "ours (RecMAE's budget)",
            'training epochs'),
        'batch_size': ('slots', 'as `recmae`',
            'mini-batch size'),
        'lr': ('–', 'as `recmae`',
            'AdamW peak learning rate'),
        'weight_decay': ('–', 'as `recmae`',
            'AdamW weight decay'),
        'warmup_epochs': ('epochs', 'as `recmae`',
            'linear warm-up before cosine decay'),
        'seed': ('–', 'ours',
            'model initialisation, training masks and sensing ratios'),
        'precision': ('–', 'as `recmae`',
            'forward precision (see `recmae.precision`)'),
    }

    train_sensing_ratios: list[float] = setting(
        each(ratio), 'a non-empty list of ratios in (0, 1] (one drawn per training batch)',
        '–', "ours (Table II's ρ)",
        'sensing ratios; one is drawn per training batch, so one model serves every ρ')
    r_patch: float = setting(share, 'a ratio in [0, 1)', '–', 'as `recmae`', 'patch-mask ratio in training')
    r_patch_inference: float = setting(
        share, 'a ratio in [0, 1)',
        '–', 'as `recmae`',
        'patch-mask ratio at inference (notebook 04 also reports 0)')
    patch_draws: int = setting(
        positive, 'an integer >= 1 (inference patch-mask draws shared by every slot, averaged)',
        'draws', 'as `recmae`',
        'shared inference patch-mask draws, averaged')


@section
class RecmaeScaling(Section):
    """One training run per width and budget, each with its own warm-up and cosine decay over its budget; layers,
    heads, batch, learning rate and patch masks are the `recmae` section's. A stage of its own (`recmae_scaling`):
    nothing in the main pipeline depends on it. cpu: 22.7 s per epoch at D 64 and 15.2 s at D 32 on one thread, 93
    epochs per width; `make studies` trains the ten runs two at a time on one thread each (`python -m laeutils.pool
    scaling`): 29.2 min (`results/studies/timings/pool/scaling.json`), and the notebook then evaluates them in 2.9
    min. The ten finished runs are shipped (`checkpoints/recmae_scaling/`, 26 MB), so a fresh clone's notebook 11
    only evaluates them.
    """

    name: ClassVar[str] = 'recmae_scaling'
    title: ClassVar[str] = "(beyond the paper: RecMAE's compute scaling, notebook 11)"

    embed_dims: list[int] = setting(
        each(at_least(2)), 'a non-empty list of widths D >= 2 (each even and divisible by recmae.heads)',
        '–', 'ours',
        'widths D (each even and divisible by `recmae.heads`)')
    epochs: list[int] = setting(
        each(positive, at_least_n=2), 'a list of at least two training budgets >= 1 epoch (one run each)',
        'epochs', 'ours',
        'training budgets, one run each (log-spaced)')
    warmup_fraction: float = setting(
        share, "a share of each run's epochs in [0, 1) (at least one epoch)",
        '–', 'as `recmae` (40 / 2000, 7 / 120)',
        'warm-up share of each run (at least 1 epoch, never all)')
    fit_from_epochs: int = setting(
        positive, 'an integer >= 1: the power law is fitted on the budgets of at least this many epochs',
        'epochs', 'ours',
        'the power law is fitted on the budgets of at least this many epochs')
    extrapolate_to: int = setting(
        positive, 'an integer >= 1 (epochs; the paper trains 2000)',
        'epochs', 'the paper',
        'the budget the fit is extrapolated to')
    long_run_epochs: int | None = setting(
        optional(at_least(2)), "an integer >= 2 (epochs of one longer run of the recmae section's width by the "
        "study's recipe, a held-out test of the fit), or null for none",
        'epochs', 'ours (issue 44)',
        'one longer run at `recmae.embed_dim` by the same recipe (warm-up share, cosine decay over all its epochs): '
        "a held-out test of the fit far beyond the study's budgets; null: none")
    long_run_snapshots: list[int] = setting(
        each(positive, at_least_n=0), "a list of epochs >= 1 (possibly empty) at which the long run's weights are "
        'also evaluated, each below long_run_epochs',
        'epochs', 'ours',
        "that run's weights also evaluated at these epochs on its way (its learning rate not yet decayed: where the "
        'schedule stands, not a finished run of that budget)')
    seed: int = setting(nonneg, 'an integer >= 0', '–', 'ours', 'model initialisation and training masks of every run')


@section
class TrainingSeeds(Section):
    """RecMAE, RecMAE-TPS and the AE trained again with these seeds, each with its own section's other settings; the
    section's own `seed` is the main stage's run. cpu: two more runs of each, about 2.2 hours on 1 thread beside
    another job (132 min in `results/studies/timings/12_training_seeds.json`; the two RecMAE runs are most of it).
    """

    name: ClassVar[str] = 'training_seeds'
    title: ClassVar[str] = '(beyond the paper: the spread over training seeds, notebook 12)'

    seeds: list[int] = setting(
        each(nonneg), "a non-empty list of integers >= 0 (trained beside each section's own seed)",
        '–', 'ours (the issue asks for ≥ 3 seeds in all)',
        "the extra training seeds (distinct, none equal to a section's own seed)")


@section
class Ae(Training):
    """The slot's T frames are stacked as input channels with the mask (T + 1 channels); trained at
    `recmae.train_sensing_ratio` like RecMAE.
    """

    name: ClassVar[str] = 'ae'
    title: ClassVar[str] = '(baseline: deep completion autoencoder, Teganya & Romero 2021)'
    notes: ClassVar[dict] = {
        'epochs': ('epochs', 'paper (as RecMAE)',
            'training epochs'),
        'seed': ('–', 'ours',
            'initialisation and training masks'),
        'precision': ('–', 'ours',
            'forward precision (see `recmae.precision`). cpu: fp32. bf16 was 1.6× as fast as fp32 on an Intel CPU '
            'with AMX, with the test MSE within the training-seed spread '
            '(`results/benchmarks/reconstruction_training.json`), but a CPU without native bf16 emulates it: on an '
            'AMD EPYC with AVX2 only (2026-12-17), one training step of the cpu AE (batch 8) took 4.0–4.9 s in bf16'
            ' against 0.22–0.34 s in fp32 on 2 threads (7.4 s against 0.38 s on 1 thread), which would make the '
            "AE's 30 epochs take hours. fp32 gives the same numbers on every CPU; smoke keeps bf16 so the tests run"
            ' both precisions. On such a CPU, bf16 warns once per process (`laeutils.device.native_bf16` reads the '
            'CPU flags)'),
    }

    width: int = setting(
        positive, 'an integer >= 1 (channels of the first level)',
        'channels', 'ours',
        'channels of the first level (×2, ×4 in the deeper levels)')
    latent: int = setting(
        positive, 'an integer >= 1 (bottleneck channels)',
        'channels', 'ours',
        'bottleneck channels at 8 × 8 cells')


@section
class Evaluation(Section):
    """Table II's protocol: every method at each sensing ratio over the same random sensor masks."""

    name: ClassVar[str] = 'evaluation'

    sensing_ratios: list[float] = setting(
        each(ratio), 'a non-empty list of ratios in (0, 1]',
        '–', 'paper (Table II)',
        'ρ at which every method is evaluated')
    mask_seeds: list[int] = setting(
        each(nonneg), 'a non-empty list of integers >= 0',
        '–', 'ours',
        'seeds of the random sensor positions; every method sees the same masks')
    batch_size: int = setting(positive, 'an integer >= 1', 'slots', 'ours', 'inference batch size')
    pykrige_slots: int = setting(
        positive, 'an integer >= 1 (test slots for the pykrige check)',
        'slots', 'ours',
        'test slots on which pykrige, frame by frame, checks and times the batched kriging (at the lowest ρ)')


@section
class PlanningRec(Training):
    """RecMAE (notebook 03's checkpoint) fine-tuned on masks like the planning stage's: static sensors at a drawn
    spacing and the footprints of a drawn number of UAVs."""

    name: ClassVar[str] = 'planning_rec'
    title: ClassVar[str] = "(the planning stage's reconstructor: RecMAE fine-tuned on planning-like masks; not in the paper)"
    notes: ClassVar[dict] = {
        'epochs': ('epochs', 'ours',
            "fine-tuning epochs, starting from notebook 03's checkpoint"),
        'warmup_epochs': ('epochs', 'ours',
            'linear warm-up'),
        'seed': ('–', 'ours',
            'training masks'),
        'precision': ('–', 'as `recmae`',
            'forward precision (see `recmae.precision`)'),
    }

    spacings: list[int | None] = setting(
        each(optional(positive)), 'a non-empty list of static spacings in cells (integers >= 1, or null for none)',
        'cells', "ours (the paper's ablation values)",
        'static spacing drawn per training mask; null = no static sensors')
    n_uavs: tuple[int, int] = setting(
        ordered(nonneg), '[min, max] UAVs with 0 <= min <= max',
        'UAVs', "ours (the paper's ablation values)",
        'number of UAVs drawn per training mask, at uniformly random cells')


@section
class Planning(Section):
    """The planning environment: UAV sensors beside the static ones, each moved once per slot."""

    name: ClassVar[str] = 'planning'
    title: ClassVar[str] = '(Section V-B)'

    n_uavs: int = setting(positive, 'an integer >= 1 (M_d)', 'UAVs', 'paper', 'M_d')
    static_spacing: int | None = setting(
        optional(positive), 'an integer >= 1 (cells), or null for none',
        'cells', 'paper',
        'spacing of the static sensor grid (offset spacing/2); null = no static sensors; at most H')
    init_positions: str | list[tuple[int, int]] = setting(
        formation, "'quadrants', 'centre', 'corners' (laeutils.planning.env.FORMATIONS) or a list of n_uavs [row, "
        'col] cells',
        'formation or (row, col) cells', 'ours (the paper does not state the start)',
        "the UAVs' start: `quadrants` = the quadrant centres (16, 16), (48, 48), (16, 48), (48, 16) on 64 × 64, the "
        "first M of them (main setting: from here Random under `stage1` is closest to the paper's 361.55); `centre` "
        "= a 2 × 2 formation 4 cells apart around the centre (notebook 06's second setting); `corners` = one cell in "
        'from the corners; or a list of M [row, col] cells (`laeutils.planning.env.FORMATIONS`)')
    max_move: int = setting(
        positive, 'an integer >= 1 (cells per axis per slot)',
        'cells', 'paper',
        'largest move per axis per slot; at most H − 1')
    uav_footprint: int = setting(
        odd, 'an odd integer >= 1 (cells)',
        'cells', 'paper',
        'a UAV senses footprint × footprint cells (odd, at most H)')
    static_footprint: int = setting(
        odd, 'an odd integer >= 1 (cells)',
        'cells', 'paper',
        'a static sensor senses its own cell (odd, at most H)')
    history: int = setting(
        positive, 'an integer >= 1 (slots K in the observations)',
        'slots', 'ours',
        'K past slots in the observations (at most n_T); each observation also carries the slot clock t / (n_T − 1)')
    reward_offset: float = setting(None, 'a number (reward = offset - MSE)', 'dB²', 'paper', 'reward = offset − E_t')
    reward_reconstructor: str = setting(
        one_of(REWARD_RECONSTRUCTORS), f"one of {list(REWARD_RECONSTRUCTORS)} (stage1: the Table II RecMAE)",
        '–', "ours (the paper's is `stage1`)",
        "the reward's reconstructor of notebook 06's example trajectory: `stage1` (the Table II RecMAE, the paper's "
        'protocol), `tuned` (RecMAE fine-tuned on planning masks, notebook 05), `tps` or `kriging` (each planner run '
        'names its own training reward)')
    rewards: list[str] = setting(
        distinct_holding(REWARD_RECONSTRUCTORS, "stage1"), f"a list without repeats of {list(REWARD_RECONSTRUCTORS)} "
        "holding stage1 (the paper's): the reward reconstructors every planner and yardstick is evaluated under",
        '–', 'ours (the paper evaluates under `stage1`)',
        "the reward reconstructors every planner and yardstick is evaluated under (notebooks 06, 07, 08, 10; 06's "
        'heuristics also under `tps`); must hold `stage1`. The cpu profile drops `tuned`: it doubled the oracle, '
        'floor, open-loop and policy evaluations (about 55 min of 2 cores from scratch, issue 25 item 4) for columns '
        'beyond the paper, where MADP came within 5 % of Random')
    reward_r_patch: float = setting(
        share, "a ratio in [0, 1): the RecMAE rewards' inference patch mask (0: none, deterministic)",
        '–', 'ours (Algorithm 1: 0.75)',
        'the inference patch mask of the RecMAE rewards (`stage1`, `tuned`). 0 keeps every token: a deterministic '
        "reward. Measured (`studies/reward_noise/`, 24 cases of one UAV's 25 moves, 32 held-out draws): under "
        "`stage1` one draw's noise is 3.60 dB² against a local signal (std of the moves' expected error) of 0.41 "
        "dB²; choosing a move by its own batch row's draw (before) costs 0.56 dB² per UAV step, by one shared draw "
        '0.28, by 4 shared draws 0.11, by 16 shared draws 0.047, without the patch mask 0.097 (`tuned`: 0.083 / '
        '0.039 / 0.022 / 0.010 / 0.016 against a local signal of 0.089). No affordable Algorithm-1 option costs '
        'under a tenth of the local signal (16 draws come nearest at 16 forward passes per slot), so the rewards run '
        'without the patch mask: deterministic, at the cost of one unmasked pass (about two masked ones). Algorithm '
        '1 with shared draws stays one setting away (`reward_r_patch: 0.75`, `reward_patch_draws: 16`)')
    reward_patch_draws: int = setting(
        positive, 'an integer >= 1: shared inference patch-mask draws averaged by the RecMAE rewards',
        'draws', 'ours',
        'with `reward_r_patch` > 0: shared patch-mask draws averaged by the RecMAE rewards (K draws cost K forward '
        'passes per slot)')
    repeats: int = setting(positive, 'an integer >= 1', '–', 'paper', 'repeats for the cumulative MSE')
    seed: int = setting(nonneg, 'an integer >= 0', '–', 'ours', "planners' random moves and the notebook's masks")
    floor_candidate_step: int = setting(
        positive, "an integer >= 1 (cells between the placement floor's candidates)",
        'cells', 'ours (a yardstick, not in the paper)',
        'the placement floor places each footprint greedily on a grid of candidate centres this many cells apart '
        '(offset step/2); cost n_T · M · (H/step)² reconstructions per test episode: step 16 ≈ 2 min per reward '
        'reconstructor on 2 cores, step 8 ≈ 8 min')
    floor_refine_radius: int = setting(
        nonneg, 'an integer >= 0 (cells each UAV may move per refinement step)',
        'cells', 'ours (a yardstick)',
        "the floor's coarse placement (the candidate grid plus the start cells, kept only where it beats the start "
        'placement) is refined by coordinate descent: each UAV in turn takes its best cell within ± this many cells; '
        "with a deterministic reward the floor is then at most Static UAVs' error in every slot. 0: no refinement")
    floor_refine_sweeps: int = setting(
        nonneg, 'an integer >= 0 (coordinate-descent sweeps over the UAVs)',
        'sweeps', 'ours (a yardstick)',
        'at most this many coordinate-descent sweeps over the UAVs (each costs n_T · M · (2·radius + 1)² '
        'reconstructions per episode); it stops early when no UAV moves')
    open_loop_episodes: int = setting(
        nonneg, 'an integer >= 0 (training episodes the open-loop yardstick is searched on; 0: no open-loop yardstick)',
        'training episodes', 'ours (a yardstick)',
        'the open-loop yardstick (the best fixed move sequence, the same in every episode, flown whatever the UAVs '
        'observe) is searched slot by slot and UAV by UAV on the first this many training episodes, from the main '
        'start, under the stage1 and tuned rewards; it costs (n_T − 1) · M · (2·max_move + 1)² reconstructions per '
        'episode; 0: none. A learned policy below it uses its observations')


@section
class PlannerLearning(Section):
    """What decides a planner's training outcome: the `planner_training` keys bar the bookkeeping
    (`checkpoint_every`). `laeutils.planning.maddpg.MADDPGConfig` extends it by the planner's encoder, actor head
    and seed."""


    name: ClassVar[str] = 'planner_training'

    episodes: int = setting(
        positive, 'an integer >= 1 (training episodes)',
        'episodes', 'paper (2000 epochs)',
        'training episodes, drawn from the training split')
    n_envs: int = setting(
        positive, 'an integer >= 1 (episodes stepped together)',
        'episodes', 'ours',
        'episodes stepped together: one batched reconstruction per slot')
    gamma: float = setting(ratio, 'a discount in (0, 1]', '–', 'ours', 'discount γ')
    tau: float = setting(ratio, 'a soft-update rate in (0, 1]', '–', 'ours', "soft target update θ' ← τθ + (1 − τ)θ'")
    lr_actor: float = setting(positive, 'a positive learning rate', '–', 'ours', 'AdamW learning rate of the actor')
    lr_critic: float = setting(positive, 'a positive learning rate', '–', 'ours', 'AdamW learning rate of the critic')
    lr_decay_from: float = setting(
        share, 'a fraction of the episodes in [0, 1)',
        'share of the episodes', 'paper (epoch 1300 of 2000)',
        'both learning rates decay linearly to 0 from here')
    explore_sigma: float = setting(
        nonneg, 'a standard deviation >= 0 (actions in [-1, 1])',
        'action units ([−1, 1])', 'ours',
        'std of the Gaussian exploration noise at the start')
    explore_fraction: float = setting(
        ratio, 'a fraction of the episodes in (0, 1]',
        'share of the episodes', 'paper (500 of 2000)',
        'the noise decays linearly to `explore_sigma_min` over this share')
    explore_sigma_min: float = setting(
        nonneg, 'a standard deviation >= 0',
        'action units', 'ours',
        'exploration std after the decay: large enough to keep changing moves (at `max_move` 2 an action rounds to '
        'the next cell past 0.25; 0.02 never did)')
    batch_size: int = setting(
        positive, 'an integer >= 1 (transitions per update)',
        'transitions', 'ours',
        'transitions per update')
    buffer_size: int = setting(
        positive, 'an integer >= 1 (transitions)',
        'transitions', 'ours',
        'replay capacity (2000 episodes × 9 moves = 18000 transitions: the oldest are overwritten); stored '
        'compactly, 43 kB per transition (430 MB at 10000)')
    updates_per_step: int = setting(
        positive, 'an integer >= 1',
        '–', 'ours',
        'gradient updates per step of `n_envs` episodes')
    learning_starts: int = setting(
        nonneg, 'an integer >= 0 (transitions), at most buffer_size',
        'transitions', 'ours',
        'transitions collected before the first update (at most `buffer_size`)')
    reward_scale: float = setting(
        positive, 'a positive factor',
        '–', 'ours',
        'the reward 30 − E_t (dB²) is multiplied by this for learning')
    pool: int = setting(
        positive, 'an integer >= 1 dividing the grid (cells)',
        'cells', 'ours',
        'observations average-pooled 64 × 64 → 16 × 16 (positions max-pooled so no UAV vanishes); divides H')
    width: int = setting(
        positive, 'an integer >= 1 (channels)',
        'channels', 'ours',
        'channels of the first conv layer (the second has twice as many)')
    dim: int = setting(
        even, 'an even integer >= 2 (state feature width D)',
        '–', 'ours',
        'state feature width D (even: the sin-cos temporal table)')
    hidden: int = setting(positive, 'an integer >= 1', '–', 'ours', 'MLP width of the heads and the critic')
    diffusion_steps: int = setting(
        positive, 'an integer >= 1 (T)',
        'steps', 'paper',
        "T denoising steps of MADP's DDPM actor (VP schedule b_min 0.1, b_max 2.0: ours)")
    bc_weight: float = setting(
        nonneg, "a weight >= 0 (η; 0 = the paper's actor loss)",
        '–', 'paper (Eq. actor_loss has no BC term)',
        "η of the actor loss −Q/|Q| + η·L_d (Diffusion-QL's form: L_d the denoising loss of Eq. diffusion_loss on "
        "replayed actions); 0 = the paper's loss −Q. Measured: η = 0.1 gave 152.93 ± 6.70 dB² against η = 0's 144.00 "
        '± 4.51 (1000 episodes, 3 seeds, `studies/planner_recipe/results/planner_recipe_stage1_madp_e1000.md`)')
    twin_critics: bool = setting(
        None, "true or false (TD3's two critics)",
        '–', 'ours (TD3)',
        'two critics; the target is the smaller of their targets (against the over-estimation that drives an actor '
        'to one saturated move)')
    policy_delay: int = setting(
        positive, 'an integer >= 1 (critic updates per actor update)',
        'updates', 'ours (TD3)',
        'critic updates per actor and target update')
    target_noise: float = setting(
        nonneg, 'a standard deviation >= 0 (target policy smoothing)',
        '–', 'ours (TD3)',
        'std of the noise on the target actions (target policy smoothing); 0 = none')
    target_noise_clip: float = setting(
        nonneg, 'a bound >= 0 on the target noise',
        '–', 'ours (TD3)',
        'the target noise is clipped to ± this')
    actor_starts: int = setting(
        nonneg, 'an integer >= 0 (transitions before the actor updates)',
        'transitions', 'ours',
        'transitions stored before the actor updates; before, the critic learns alone on the uniform random warm-up '
        '(`learning_starts`) and the first noisy episodes')
    max_grad_norm: float = setting(
        nonneg, 'a norm >= 0 (0 = no clipping)',
        '–', 'ours',
        'gradient-norm clipping of the actor and the critics (norms before clipping are logged); 0 = none')
    pretanh_penalty: float = setting(
        nonneg, 'a weight >= 0 on the squared pre-tanh actions',
        '–', 'ours',
        "λ of λ·mean(relu(|pretanh| − pretanh_free)²) in the actor loss: keeps the actions off the tanh's flat ends")
    pretanh_free: float = setting(
        nonneg, 'a pre-tanh magnitude >= 0 below which the penalty is 0',
        '–', 'ours',
        '|pretanh| up to this is free of the penalty (0: the whole square). atanh(0.8): only the saturating excess '
        'is penalised, and every move stays reachable (rint(0.8 · 2) = 2). Measured with `python -m '
        'studies.planner_recipe.planner_recipe --reward stage1 --planners madp --episodes 2000 --set '
        'pretanh_penalty=λ pretanh_free=1.0986` (10 test episodes): λ 0.001 on the whole square (before) 132.96 / '
        '133.32 dB² with 30 / 50 % of the actions saturated (seeds 0, 1); λ 0.1 on the excess 131.64 dB², 0.3 % '
        'saturated; λ 1 138.04 dB², 0 % (`studies/planner_recipe/results/planner_recipe_stage1.json`)')
    reward_baseline: str = setting(
        one_of(('static', 'none')), "'static' (learn from E_t^Static - E_t) or 'none' (30 - E_t)",
        '–', 'ours',
        '`static`: the agents learn from E_t^Static − E_t (dB² × `reward_scale`), the error Static UAVs would have '
        'in that slot minus ours: the same optimum as −E_t, without the action-independent part that made Q a clock; '
        "`none`: the environment's 30 − E_t")
    position_inputs: bool = setting(
        None, 'true or false (UAV coordinates into the actors and critics)',
        '–', 'ours',
        "every UAV's (row, col) / 63, in agent order, as an input of the actors and the critics (the state's "
        'position channel sums the UAVs, and pooling blurs positions)')
    reward_normalise: bool = setting(
        None, 'true or false (learning rewards / their warm-up std)',
        '–', 'ours',
        'the learning rewards are divided by their std over the uniform random warm-up (`learning_starts` '
        'transitions), fixed from then on and kept in the checkpoint: the optimum is unchanged and the critic sees '
        'unit-scale rewards, whether E_t^Static − E_t is 0.1 dB² (TPS) or several dB² (RecMAE)')

    def rules(self) -> None:
        """A warm-up threshold the replay buffer can reach: it never holds more than buffer_size transitions, so
        a larger threshold would leave the actor or the critics untrained, silently."""
        for key in ("learning_starts", "actor_starts"):
            if getattr(self, key) > self.buffer_size:
                fail(f"planner_training.{key}", getattr(self, key),
                     f"at most planner_training.buffer_size = {self.buffer_size} transitions (the replay buffer "
                     "never holds more, so the updates would never start)")


@section
class PlannerTraining(PlannerLearning):
    """Shared by every run; the planner, its reward reconstructor and seed come from `planner_runs`. The paper states
    only the episode count, the two schedules and T; every other value is ours, chosen small enough for 2 CPU cores
    (measured: `benchmarks/madp_throughput.py`, `results/benchmarks/madp.json`).

    The critic experiments of issue 24 (`critic: glimpse`, `glimpse_radius`, `actor_glimpse`,
    `counterfactual_moves`) left the package with their findings: `studies/critic_ranking/README.md`.
    """

    name: ClassVar[str] = 'planner_training'
    title: ClassVar[str] = '(Section IV-B: MADP and the MADDPG baselines; `laeutils.planning.maddpg.MADDPGConfig`)'

    checkpoint_every: int = setting(
        positive, 'an integer >= 1 (training iterations between resume checkpoints)',
        'iterations', 'ours',
        'iterations (of `n_envs` episodes) between resume checkpoints (`data/planner_checkpoints/<run>/resume.pt`, '
        'dropped when the run finishes)')


@section
class PlannerRun(Section):
    """A mapping run name → `{planner, reward, seed, static_spacing, n_uavs[, episodes]}`, one line per run in
    `params.yaml`; notebook 07 trains and evaluates one entry, notebook 08 compares the runs of the main
    configuration (`planning.n_uavs`, `planning.static_spacing`, `planner_training.episodes`), notebook 10 the
    ablation runs. Adding a seed, a spacing or a planner is one line here (then `dvc repro`). A profile may add runs
    or give a run its own `episodes` (two runs that differ only in a default-valued `episodes` are the same
    configuration: refused), or drop a run of the paper profile with `run: null`.

    Runs (every profile): MADP, MADDPG-CNN-Attention and MADDPG-CNN on the `stage1` reward with seeds 0, 1, 2, and
    MADP on the `tuned` reward with seed 0 (4 UAVs, spacing 16); the ablation runs, MADP on `stage1`, seeds 0 and 1,
    at spacing 4, 8 and none (4 UAVs) and with 1, 2 and 3 UAVs (spacing 16): in the paper and smoke profiles the
    main MADP runs are their shared configuration. The `cpu` profile trains the ablation runs for 500 episodes (a
    quarter of the paper's, so that two seeds per configuration cost what one seed at 1000 did: ~3.3 min each on one
    core) and adds `madp-sp16-u4-s0` and `-s1` (the shared configuration at 500 episodes), so the ablation compares
    runs of equal training, and drops `madp-tuned-s0` (trained on the tuned reward, which it does not evaluate). The
    `smoke` profile drops 15 of the 22 runs (it keeps each planner, two MADP seeds and both sweeps, at spacing 4 and
    none and with 1 UAV, seed 0): every code path of notebooks 07, 08 and 10 at less than half the training cost of
    the test suite.
    """

    name: ClassVar[str] = 'planner_runs'
    title: ClassVar[str] = '(one DVC stage `train_planner@<run>` each)'

    planner: str = setting(
        one_of(PLANNERS), f"one of {list(PLANNERS)}",
        '–', 'paper',
        'MADP (temporal attention + DDPM actor), MADDPG-CNN-Attention (same encoder, deterministic actor), '
        'MADDPG-CNN (latest slot only, deterministic actor)')
    reward: str = setting(
        one_of(REWARD_RECONSTRUCTORS), f"the reward reconstructor: one of {list(REWARD_RECONSTRUCTORS)}",
        '–', 'ours (the paper: stage1)',
        "the reward's reconstructor during training (every run is evaluated under `planning.rewards`)")
    seed: int = setting(nonneg, 'an integer >= 0', '–', 'ours', 'networks, episode draws, exploration, buffer sampling')
    static_spacing: int | None = setting(
        optional(positive), 'an integer >= 1 (cells), or null for none',
        'cells', 'paper',
        'overrides `planning.static_spacing` for this run')
    n_uavs: int = setting(positive, 'an integer >= 1', 'UAVs', 'paper', 'overrides `planning.n_uavs` for this run')
    episodes: int | None = setting(
        optional(positive), 'an integer >= 1 (training episodes of this run), or null / absent for '
        'planner_training.episodes',
        'episodes', 'ours',
        'overrides `planner_training.episodes` for this run (absent: the default)', default=None)


@section
class Ablations(Section):
    """The runs of the ablation are the `planner_runs` entries of `planner`, `reward` and `episodes`; the spacing sweep
    is every such configuration with `spacing_sweep_uavs` UAVs, the UAV sweep every one with static spacing
    `uav_sweep_spacing`. Each configuration is evaluated under the reward reconstructors of `planning.rewards`
    (which must hold `reward`) beside the heuristics and yardsticks of `yardsticks`.
    """

    name: ClassVar[str] = 'ablations'
    title: ClassVar[str] = '(notebook 10: Figs. ex2_2, ex2_3)'

    planner: str = setting(
        one_of(PLANNERS), f"one of {list(PLANNERS)} (the planner the ablation trains)",
        '–', 'paper',
        'the planner the ablation trains')
    reward: str = setting(
        one_of(REWARD_RECONSTRUCTORS),
        f"the training reward reconstructor of the ablation runs: one of {list(REWARD_RECONSTRUCTORS)}",
        '–', 'paper',
        'its training reward reconstructor')
    episodes: int | None = setting(
        optional(positive), 'an integer >= 1 (training episodes of the ablation runs), or null for '
        'planner_training.episodes',
        'episodes', 'paper (null = `planner_training.episodes`, 2000)',
        'training episodes of the ablation runs (cpu: 500, two seeds per configuration at the cost of one at 1000)')
    spacing_sweep_uavs: int = setting(
        positive, 'an integer >= 1 (the UAV count the spacing sweep holds)',
        'UAVs', 'paper',
        'the UAV count the spacing sweep holds')
    uav_sweep_spacing: int | None = setting(
        optional(positive), 'an integer >= 1 (cells: the static spacing the UAV-count sweep holds), or null',
        'cells', 'paper',
        'the static spacing the UAV-count sweep holds')
    test_episodes: int | None = setting(
        optional(positive), 'an integer >= 1 (the first N test episodes), or null for all',
        'episodes', 'ours',
        'planners and yardsticks on the first N test episodes (null: all); the one-step oracle costs ~80 s per '
        'reward and 4 UAVs on 10 episodes on 2 cores')
    yardsticks: list[str] = setting(
        distinct_holding(ABLATION_YARDSTICKS, "random"), f"a list without repeats of {list(ABLATION_YARDSTICKS)} "
        "holding random (the room's and the claims' base): the heuristics and yardsticks beside "
        'MADP per configuration',
        '–', 'ours (the paper shows MADP alone)',
        'the heuristics and yardsticks evaluated beside MADP in every configuration; must hold `random`. Without '
        '`floor` the tables have no MADP room share. The cpu profile drops the one-step oracle and the placement '
        'floor per configuration: 16 and 30 min of one core from scratch on 10 test episodes '
        "(`results/timings/pool/planning.json`, 7 configurations), a quarter of the planning phase's cut to the "
        '150-min budget (issue 25 item 4)')


@section
class PlanningSettings(Section):
    """One setting varied at a time around the `planning` section; Random, Greedy, the one-step oracle and the
    placement floor only (no training), under `stage1`, `tuned` and `tps`.
    """

    name: ClassVar[str] = 'planning_settings'
    title: ClassVar[str] = '(notebook 09: where planning matters; ours, not in the paper)'

    formations: list[str] = setting(
        each(one_of(FORMATION_NAMES)), f"a non-empty list of formation names from {list(FORMATION_NAMES)}",
        '–', 'ours',
        "the UAVs' starts tried (`planning.init_positions` names)")
    max_moves: list[int] = setting(
        each(positive), 'a non-empty list of integers >= 1 (cells per axis per slot)',
        'cells', 'ours (the paper: 2)',
        'move limits per axis per slot tried (at most H − 1)')
    uav_footprints: list[int] = setting(
        each(odd), 'a non-empty list of odd integers >= 1 (cells)',
        'cells', 'ours (the paper: 3)',
        'UAV footprints tried (odd)')
    oracle_moves_per_axis: int = setting(
        at_least(2), "an integer >= 2 (the one-step oracle's candidate moves per axis, spread evenly over ±max_move; "
        'all moves when max_move is small enough)',
        'moves', 'ours',
        'the one-step oracle tries this many moves per axis spread evenly over ±max_move (all of them at max_move '
        '2), so its cost does not grow with the move limit')
    test_episodes: int | None = setting(
        optional(positive), 'an integer >= 1 (the first N test episodes), or null for all',
        'episodes', 'ours',
        'the first N test episodes (null: all)')


SECTIONS = {c.name: c for c in (Run, Grid, Channel, Mobility, Dataset, Recmae, RecmaeTps, RecmaeScaling, TrainingSeeds, Ae,
                                Evaluation, PlanningRec, Planning, PlannerTraining, Ablations, PlanningSettings)}
"""section name -> its class, in the order of docs/parameters.md (planner_runs, a mapping of PlannerRun, after
planner_training)"""
DOCUMENTED = tuple(c for s in SECTIONS.values() for c in ((s, PlannerRun) if s is PlannerTraining else (s,)))
"""every section class as docs/parameters.md shows them: a planner run's keys after planner_training"""
