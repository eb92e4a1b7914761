"""The reconstruction sections: the optimiser settings every trained model shares (`Training`), RecMAE,
RecMAE-TPS, the AE, the evaluation protocol, the planning stage's reconstructor, and the two studies of notebooks 11
and 12."""
from typing import ClassVar

from laeutils.core.settings.fields import (
    PRECISIONS,
    Section,
    at_least,
    each,
    fail,
    nonneg,
    one_of,
    optional,
    ordered,
    positive,
    ratio,
    section,
    setting,
    share,
)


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
    epochs per width; `make studies` trains the ten runs two at a time on one thread each (`python -m laeutils.pipeline.pool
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
            ' both precisions. On such a CPU, bf16 warns once per process (`laeutils.core.device.native_bf16` reads the '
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
