# Parameter profiles. `paper` holds every parameter at the paper's value (Table I and Sec. V);
# `cpu` and `smoke` override only what they must. Activate one with
#   python -m laeutils.core.params use cpu        (or: make profile PROFILE=cpu)
# which rewrites params.yaml, the file DVC tracks; `dvc repro` then reruns exactly the stages
# whose parameters changed. See docs/parameters.md for every key.
paper:
  run:
    threads: 2                 # CPU threads for numpy/torch (set explicitly in every notebook)
    device: auto               # where the learned reconstructors train and infer: auto (cuda if visible), cpu, cuda
  grid:
    area_m: 256.0              # side of the square area X, m
    cell_m: 4.0                # Δx = Δy, m  -> H = W = 64 cells
  channel:
    h_sensor_m: 50.0           # sensor (UAV) altitude, m
    frequency_hz: 1.8e+9       # f, Hz
    d0_m: 1.0                  # reference distance of PL_d0, m (not stated in the paper)
    n_los: 2.2                 # path-loss exponents
    n_nlos: 3.8
    a_los: 9.61                # Al-Hourani urban LOS fit, θ in degrees
    b_los: 0.16
    ue_tx_power_dbm: 20.0      # P_UE, dBm
    sigma_nlos_db: 6.0         # shadowing std σ_NLOS, dB
    d_corr_m: 50.0             # Gudmundson decorrelation distance, m
  mobility:
    n_ues: [3, 5]              # N ~ U{N_min..N_max} per episode
    speed_mps: [1.0, 1.5]      # walking speed, m/s
    road_width_m: 12.0         # width of each of the two crossing roads, m (not stated in the paper)
    turn_prob: 0.3             # probability of turning at the intersection (not stated in the paper)
    frame_interval_s: 1.0      # time between frames, s (not stated in the paper)
  dataset:
    seed: 2025
    train_episodes: 100        # 100 episodes x 10 slots = 1000 training samples
    test_episodes: 20          # 20 x 10 = 200 test samples
    slots_per_episode: 10      # n_T
    frames_per_slot: 16        # T_i
  recmae:
    patch_size: [2, 8, 8]      # P_t, P_h, P_w
    embed_dim: 768             # D: not stated in the paper; ViT-Base width
    encoder_layers: 12         # L_e
    decoder_layers: 12         # L_d
    heads: 12                  # h
    mlp_ratio: 4.0
    r_patch: 0.75              # patch-mask ratio in training
    r_patch_inference: 0.75    # Algorithm 1 masks patches at inference too
    patch_draws: 1             # inference patch masks, drawn once and shared by every slot; the output is their mean
                               # (Algorithm 1 draws one; shared, a slot's reconstruction never depends on its batch row)
    train_sensing_ratio: 0.10  # ρ = 1 - r_pixel during training
    epochs: 2000
    batch_size: 32             # not stated in the paper
    lr: 1.5e-4                 # AdamW peak learning rate (not stated in the paper)
    weight_decay: 0.05
    warmup_epochs: 40
    checkpoint_every: 50
    seed: 0
    precision: bf16            # mixed precision: torch.autocast(bf16) per forward, on the GPU (or this CPU's AMX)
  recmae_tps:                  # beyond the paper: RecMAE predicting the residual of the thin-plate spline
    train_sensing_ratios: [0.10, 0.05, 0.03]   # one drawn per batch: one model for every ρ of Table II
    r_patch: 0.75              # the dual mask as RecMAE's
    r_patch_inference: 0.75
    patch_draws: 1
    epochs: 2000               # the training budget of RecMAE
    batch_size: 32
    lr: 1.5e-4
    weight_decay: 0.05
    warmup_epochs: 40
    checkpoint_every: 50
    seed: 0
    precision: bf16
  ae:                          # deep completion autoencoder baseline (Teganya & Romero 2021)
    width: 32                  # channels of the first level (x2, x4 deeper); not stated in the paper
    latent: 128                # bottleneck channels at 8 x 8 cells
    epochs: 2000               # as RecMAE
    batch_size: 32
    lr: 1.0e-3
    weight_decay: 1.0e-4
    warmup_epochs: 10
    checkpoint_every: 50
    seed: 0
    precision: bf16
  recmae_scaling:              # beyond the paper: RecMAE's test MSE against training epochs (notebook 11)
    embed_dims: [384, 768]     # widths D (the recmae section's layers, heads and optimiser)
    epochs: [50, 100, 200, 500, 1000, 2000]   # one run per budget, each with its own warm-up and cosine decay
    warmup_fraction: 0.02      # warm-up share of each run (the recmae section: 40 of 2000 epochs)
    fit_from_epochs: 100       # the power law is fitted on the budgets of at least this many epochs
    extrapolate_to: 2000       # epochs: the paper's budget
    long_run_epochs: null      # one longer run of the recmae width (a held-out test of the fit): none, 2000 is the paper's
    long_run_snapshots: []     # epochs at which the long run's weights are also evaluated, on its way
    seed: 0
  training_seeds:              # beyond the paper: RecMAE, RecMAE-TPS and the AE trained again with these seeds (notebook 12)
    seeds: [1, 2]              # beside each section's own seed 0: three training seeds in all
  planning_rec:                # RecMAE fine-tuned on planning-like masks for the reward (not in the paper)
    epochs: 200
    batch_size: 32
    lr: 1.0e-4
    weight_decay: 0.05
    warmup_epochs: 5
    checkpoint_every: 20
    seed: 1
    precision: bf16
    spacings: [4, 8, 16, null] # static spacings drawn per training mask (null = no static sensors)
    n_uavs: [1, 4]             # UAVs drawn per training mask, at random cells
  planning:                    # Section V-B
    n_uavs: 4                  # M_d
    static_spacing: 16         # cells between static sensors (null = none)
    init_positions: quadrants  # the UAVs start at the quadrant centres (16, 16), (48, 48), (16, 48), (48, 16) (not stated
                               # in the paper; from here Random under stage1 is closest to its 361.55); or centre, corners, a list
    max_move: 2                # cells per axis per slot
    uav_footprint: 3           # a UAV senses 3 x 3 cells
    static_footprint: 1        # a static sensor senses its own cell
    history: 4                 # K past slots in the observations (not stated in the paper)
    reward_offset: 30.0        # reward = 30 - E_t
    reward_reconstructor: tuned  # the reward's reconstructor: stage1 (Table II RecMAE, the paper's), tuned, tps, kriging
    rewards: [stage1, tuned]   # every planner and yardstick is evaluated under these (notebooks 06-08, 10; 06's
                               # heuristics also under tps); tuned = the planning-tuned RecMAE (ours)
    reward_r_patch: 0.0        # the RecMAE rewards' inference patch mask: 0 = none, a deterministic reward (ours:
                               # studies/reward_noise/README.md; Algorithm 1's 0.75 costs a planner more per choice)
    reward_patch_draws: 1      # shared patch-mask draws the RecMAE rewards average (when reward_r_patch > 0)
    repeats: 5                 # repeats for the cumulative MSE
    seed: 0
    floor_candidate_step: 4    # placement floor: candidate footprint centres every 4 cells (ours; a yardstick, not in the paper)
    floor_refine_radius: 2     # then coordinate descent: each UAV in turn within ±2 cells while the error falls
    floor_refine_sweeps: 3     # at most 3 sweeps over the UAVs (0: no refinement)
    open_loop_episodes: 16     # the open-loop yardstick's moves are searched on the first 16 training episodes
  planner_training:            # MADP and the MADDPG baselines (laeutils.planning.maddpg.MADDPGConfig); "ours" = not in the paper
    episodes: 2000             # training episodes (the paper: 2000 epochs)
    n_envs: 8                  # episodes stepped together, one batched reconstruction per slot (ours)
    gamma: 0.95                # discount (ours)
    tau: 0.01                  # soft target update rate (ours)
    lr_actor: 3.0e-4           # AdamW (ours)
    lr_critic: 1.0e-3          # (ours)
    lr_decay_from: 0.65        # learning rates decay linearly to 0 from here (the paper: epoch 1300 of 2000)
    explore_sigma: 0.3         # Gaussian exploration std on actions in [-1, 1] (ours)
    explore_fraction: 0.25     # exploration decays over this share of the episodes (the paper: 500 of 2000)
    explore_sigma_min: 0.15    # keeps changing moves: at max_move 2 a move rounds to the next cell past 0.25 (ours)
    batch_size: 64             # transitions per update (ours)
    buffer_size: 10000         # replay capacity in transitions (ours; 2000 episodes give 18000)
    updates_per_step: 1        # gradient updates per step of n_envs episodes (ours)
    learning_starts: 256       # transitions before the first update (ours)
    reward_scale: 0.1          # rewards 30 - E_t are scaled by this for learning (ours)
    pool: 4                    # observations average-pooled 64 x 64 -> 16 x 16 cells (ours)
    width: 16                  # conv channels (ours)
    dim: 64                    # state feature width D (ours)
    hidden: 128                # MLP width (ours)
    diffusion_steps: 6         # T denoising steps (the paper: 6)
    bc_weight: 0.0             # η of the denoising loss in MADP's actor loss (-Q/|Q| + η L_diffusion); 0 = -Q only
    twin_critics: true         # TD3's twin critics, the smaller target (ours: the paper's MADDPG has one)
    policy_delay: 2            # critic updates per actor update (TD3; ours)
    target_noise: 0.2          # target policy smoothing std (TD3; ours)
    target_noise_clip: 0.5
    actor_starts: 1024         # transitions before the actor updates: the critic warms up alone (ours)
    max_grad_norm: 1.0         # gradient clipping of the actor and the critics (ours)
    pretanh_penalty: 0.1       # penalty on the pre-tanh actions' squared excess over pretanh_free, against saturation (ours)
    pretanh_free: 1.0986       # atanh(0.8): |a| up to 0.8 is free, and rint(0.8 · max_move) reaches every move (ours)
    reward_baseline: static    # learn from E_t^Static - E_t (same optimum as -E_t, no action-independent part; ours)
    position_inputs: true      # every UAV's (row, col) into the actors and critics (pooling blurs positions; ours)
    reward_normalise: true     # learning rewards divided by their std over the random warm-up (ours)
    checkpoint_every: 25       # training iterations between resume checkpoints
  planner_runs:                # one training run each (notebook 07, DVC stage train_planner@<name>)
    madp-stage1-s0: {planner: madp, reward: stage1, seed: 0, static_spacing: 16, n_uavs: 4}
    madp-stage1-s1: {planner: madp, reward: stage1, seed: 1, static_spacing: 16, n_uavs: 4}
    madp-stage1-s2: {planner: madp, reward: stage1, seed: 2, static_spacing: 16, n_uavs: 4}
    cnn_attention-stage1-s0: {planner: cnn_attention, reward: stage1, seed: 0, static_spacing: 16, n_uavs: 4}
    cnn_attention-stage1-s1: {planner: cnn_attention, reward: stage1, seed: 1, static_spacing: 16, n_uavs: 4}
    cnn_attention-stage1-s2: {planner: cnn_attention, reward: stage1, seed: 2, static_spacing: 16, n_uavs: 4}
    cnn-stage1-s0: {planner: cnn, reward: stage1, seed: 0, static_spacing: 16, n_uavs: 4}
    cnn-stage1-s1: {planner: cnn, reward: stage1, seed: 1, static_spacing: 16, n_uavs: 4}
    cnn-stage1-s2: {planner: cnn, reward: stage1, seed: 2, static_spacing: 16, n_uavs: 4}
    madp-tuned-s0: {planner: madp, reward: tuned, seed: 0, static_spacing: 16, n_uavs: 4}
    # the ablations (notebook 10): MADP on the stage1 reward per static spacing (4 UAVs) and per UAV count
    # (spacing 16); the shared configuration is madp-stage1-s<seed> here. One line per configuration and seed.
    madp-sp4-s0: {planner: madp, reward: stage1, seed: 0, static_spacing: 4, n_uavs: 4}
    madp-sp8-s0: {planner: madp, reward: stage1, seed: 0, static_spacing: 8, n_uavs: 4}
    madp-nostatic-s0: {planner: madp, reward: stage1, seed: 0, static_spacing: null, n_uavs: 4}
    madp-u1-s0: {planner: madp, reward: stage1, seed: 0, static_spacing: 16, n_uavs: 1}
    madp-u2-s0: {planner: madp, reward: stage1, seed: 0, static_spacing: 16, n_uavs: 2}
    madp-u3-s0: {planner: madp, reward: stage1, seed: 0, static_spacing: 16, n_uavs: 3}
    madp-sp4-s1: {planner: madp, reward: stage1, seed: 1, static_spacing: 4, n_uavs: 4}
    madp-sp8-s1: {planner: madp, reward: stage1, seed: 1, static_spacing: 8, n_uavs: 4}
    madp-nostatic-s1: {planner: madp, reward: stage1, seed: 1, static_spacing: null, n_uavs: 4}
    madp-u1-s1: {planner: madp, reward: stage1, seed: 1, static_spacing: 16, n_uavs: 1}
    madp-u2-s1: {planner: madp, reward: stage1, seed: 1, static_spacing: 16, n_uavs: 2}
    madp-u3-s1: {planner: madp, reward: stage1, seed: 1, static_spacing: 16, n_uavs: 3}
  ablations:                   # Figs. ex2_2 / ex2_3 (notebook 10); its runs: the planner_runs entries of this
    planner: madp              # planner, training reward and episodes; the spacing sweep = those with
    reward: stage1             # spacing_sweep_uavs UAVs, the UAV sweep = those with spacing uav_sweep_spacing
    episodes: null             # training episodes of the ablation runs (null: planner_training.episodes)
    spacing_sweep_uavs: 4      # the paper: spacing 4, 8, 16, none with 4 UAVs
    uav_sweep_spacing: 16      # the paper: 1, 2, 3, 4 UAVs with spacing 16
    test_episodes: null        # yardsticks and planners on the first N test episodes (null: all)
    yardsticks: [random, greedy, static, oracle, floor]  # beside MADP in every configuration
  planning_settings:           # where planning matters (notebook 09, no training; ours, not in the paper):
    formations: [centre, quadrants, corners]   # one setting varied at a time around the `planning` section
    max_moves: [2, 4, 8]       # cells per axis per slot
    uav_footprints: [3, 5]     # cells
    oracle_moves_per_axis: 5   # the one-step oracle tries 5 x 5 moves spread over ±max_move (all 25 at max_move 2)
    test_episodes: null        # the first N test episodes (null: all)
  evaluation:
    sensing_ratios: [0.10, 0.05, 0.03]   # ρ of Table II
    mask_seeds: [0, 1, 2]      # every method sees the same random sensor positions per seed
    batch_size: 16
    pykrige_slots: 8           # slots on which pykrige (frame by frame) checks and times batched kriging

cpu:
  run:
    device: cpu                # the committed cpu numbers are CPU runs (LAE_DEVICE=cuda puts them on a GPU)
  recmae:                      # sized by measurement (notebook 03, results/tables/03_recmae_size_timing.md)
    embed_dim: 64
    encoder_layers: 4
    decoder_layers: 2
    heads: 4
    epochs: 120                # 14 s per epoch measured on 2 cores: ~30 minutes, the budget notebook 11 sized
    batch_size: 4              # small batches: more optimiser steps for the same compute
    lr: 1.0e-3
    warmup_epochs: 7           # 6 % of the epochs, as the scaling runs (recmae_scaling.warmup_fraction)
    checkpoint_every: 5
    precision: fp32            # bf16 autocast is 0.72x as fast at this width (results/benchmarks/reconstruction_training.json)
  recmae_tps:                  # the same model as recmae; 43 s per epoch measured on 2 cores (the spline of every
    epochs: 20                 # batch costs as much as the model): ~15 min, within RecMAE's 30-minute budget
    batch_size: 4
    lr: 1.0e-3
    warmup_epochs: 2
    checkpoint_every: 2
    precision: fp32            # as recmae (the spline, in float64, is half of each step)
  recmae_scaling:              # 93 epochs per width: ~35 min on 2 cores (14 s per epoch at D 64, ~7 s at D 32, batch 4)
    embed_dims: [32, 64]
    epochs: [3, 6, 12, 24, 48]   # log-spaced; the recmae section's 120 lies beyond: a test of the extrapolation
    warmup_fraction: 0.06      # as the recmae section: 7 of 120 epochs
    fit_from_epochs: 12        # the three largest budgets: below 12 epochs the error is still in its steep start
    long_run_epochs: 480       # 4x Table II's 120 epochs, D 64, one cosine schedule (issue 44): ~5.3 h of one core
                               # (40 s per epoch on an AVX-512 core, 1 thread); resumes from its checkpoint
    long_run_snapshots: [120, 240]  # that schedule's weights at 120 and 240 epochs, not decayed yet: where it stands
  ae:
    epochs: 30                 # 11 s per epoch on 2 cores in fp32 (AMX CPU; 7 s in bf16): ~6 minutes
    batch_size: 8
    warmup_epochs: 1
    checkpoint_every: 3
    precision: fp32            # bf16 is 1.6x as fast on a CPU with AMX, 18x slower without (AVX2 only; see docs/parameters.md)
  planning_rec:
    epochs: 8                  # fine-tuning from the Table II checkpoint, ~4.5 minutes
    batch_size: 4
    lr: 5.0e-4
    warmup_epochs: 1
    checkpoint_every: 1
    precision: fp32            # as recmae
  planning:
    reward_reconstructor: stage1  # notebook 06's example trajectory (tuned is not evaluated here)
    rewards: [stage1]          # the paper's protocol only: the tuned reward doubled every yardstick and evaluation
                               # (issue 25: ~55 min of 2 cores from scratch) for columns beyond the paper
    floor_candidate_step: 16   # 16 candidate cells per UAV: ~2 min per reward on 2 cores (step 8: ~8 min)
    floor_refine_sweeps: 1     # one coordinate-descent sweep (±2 cells): 100 more reconstructions per episode slot
    open_loop_episodes: 8      # 8 training episodes: (n_T − 1) · M · 25 · 8 = 7200 reconstructions per reward
  planner_runs:               # the ablation runs at a quarter of the episodes, two seeds (~3.3 min each on 1 core)
    madp-sp4-s0: {episodes: 500}
    madp-sp8-s0: {episodes: 500}
    madp-nostatic-s0: {episodes: 500}
    madp-u1-s0: {episodes: 500}
    madp-u2-s0: {episodes: 500}
    madp-u3-s0: {episodes: 500}
    madp-sp4-s1: {episodes: 500}
    madp-sp8-s1: {episodes: 500}
    madp-nostatic-s1: {episodes: 500}
    madp-u1-s1: {episodes: 500}
    madp-u2-s1: {episodes: 500}
    madp-u3-s1: {episodes: 500}
    madp-sp16-u4-s0: {planner: madp, reward: stage1, seed: 0, static_spacing: 16, n_uavs: 4, episodes: 500}
    madp-sp16-u4-s1: {planner: madp, reward: stage1, seed: 1, static_spacing: 16, n_uavs: 4, episodes: 500}
    madp-tuned-s0: null        # trained on the tuned reward: beyond the paper, and tuned is not evaluated here
  ablations:
    episodes: 500
    test_episodes: 10
    yardsticks: [random, greedy, static]  # the oracle and the floor per configuration cost 46 min of a core (issue 25)
  planning_settings:
    test_episodes: 10

smoke:                         # precision and device as the cpu profile, so the tests run both precisions
  run:
    device: cpu
  dataset:
    train_episodes: 4
    test_episodes: 2
  ae:
    width: 8
    latent: 16
    epochs: 2
    batch_size: 8
    warmup_epochs: 1
    checkpoint_every: 1
    precision: bf16
  planning_rec:
    epochs: 1
    batch_size: 8
    warmup_epochs: 0
    checkpoint_every: 1
    precision: fp32
  planning:
    repeats: 2
    floor_candidate_step: 32
    floor_refine_radius: 1
    floor_refine_sweeps: 1
    open_loop_episodes: 2
  ablations:
    test_episodes: 1           # the yardsticks of 7 configurations and 2 rewards: the largest smoke cost
  planning_settings:           # 3 settings (main, centre, max_move 4) of the 6: the grid code runs, at half the cost
    formations: [quadrants, centre]
    max_moves: [2, 4]
    uav_footprints: [3]
    test_episodes: 1
  planner_runs:                # 7 of the 16 runs (null drops a run): each planner, two MADP seeds, both sweeps
    madp-stage1-s2: null       # (the tests' seed experiments use madp-u1-s0 and madp-sp4-s0)
    madp-tuned-s0: null        # as the cpu profile (the tuned reward is still evaluated here)
    cnn_attention-stage1-s1: null
    cnn_attention-stage1-s2: null
    cnn-stage1-s1: null
    cnn-stage1-s2: null
    madp-sp8-s0: null
    madp-u2-s0: null
    madp-u3-s0: null
    madp-sp4-s1: null          # the second ablation seeds (the main configuration keeps two seeds here)
    madp-sp8-s1: null
    madp-nostatic-s1: null
    madp-u1-s1: null
    madp-u2-s1: null
    madp-u3-s1: null
  planner_training:
    episodes: 8
    n_envs: 4
    batch_size: 8
    buffer_size: 64
    learning_starts: 8
    actor_starts: 16
    width: 4
    dim: 8
    hidden: 16
    checkpoint_every: 1
  recmae:
    patch_size: [4, 16, 16]    # 64 tokens, not 512: the attention of every smoke reconstruction ~64x cheaper
    embed_dim: 32
    encoder_layers: 1
    decoder_layers: 1
    heads: 2
    mlp_ratio: 2.0
    epochs: 2
    batch_size: 8
    lr: 1.0e-3
    warmup_epochs: 1
    checkpoint_every: 1
    precision: fp32
  recmae_tps:
    epochs: 2
    batch_size: 8
    lr: 1.0e-3
    warmup_epochs: 1
    checkpoint_every: 1
    precision: fp32
  recmae_scaling:
    embed_dims: [16, 32]
    epochs: [1, 2]
    fit_from_epochs: 1
    long_run_epochs: 4         # the long run and a snapshot on its way, at the smoke width
    long_run_snapshots: [2]
  training_seeds:
    seeds: [1]
  evaluation:
    mask_seeds: [0]
    batch_size: 8
    pykrige_slots: 1
