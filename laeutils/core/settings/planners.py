"""The learned planners' sections: what decides a training's outcome (`PlannerLearning`, which
`laeutils.planning.maddpg.MADDPGConfig` extends), `planner_training` and an entry of `planner_runs`."""
from typing import ClassVar

from laeutils.core.settings.fields import (
    PLANNERS,
    REWARD_RECONSTRUCTORS,
    Section,
    even,
    fail,
    nonneg,
    one_of,
    optional,
    positive,
    ratio,
    section,
    setting,
    share,
)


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

    The critic experiments of issue 24 left the package, their keys with them, for `studies/critic_ranking/`.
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
