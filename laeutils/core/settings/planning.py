"""The planning sections: the environment (`planning`), notebook 10's ablations and notebook 09's settings."""
from typing import ClassVar

from laeutils.core.settings.fields import (
    ABLATION_YARDSTICKS,
    FORMATION_NAMES,
    PLANNERS,
    REWARD_RECONSTRUCTORS,
    Section,
    at_least,
    distinct_holding,
    each,
    formation,
    nonneg,
    odd,
    one_of,
    optional,
    positive,
    section,
    setting,
    share,
)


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
