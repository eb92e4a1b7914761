# Parameter profiles. `paper` holds every parameter at the paper's value (Table I and Sec. V);
# `cpu` and `smoke` override only what they must. Activate one with
#   python -m laeutils.params use cpu        (or: make profile PROFILE=cpu)
# which rewrites params.yaml, the file DVC tracks; `dvc repro` then reruns exactly the stages
# whose parameters changed. See docs/parameters.md for every key.
paper:
  run:
    threads: 2                 # CPU threads for numpy/torch (set explicitly in every notebook)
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
    train_sensing_ratio: 0.10  # ρ = 1 - r_pixel during training
    epochs: 2000
    batch_size: 32             # not stated in the paper
    lr: 1.5e-4                 # AdamW peak learning rate (not stated in the paper)
    weight_decay: 0.05
    warmup_epochs: 40
    checkpoint_every: 50
    seed: 0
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
  planning_rec:                # RecMAE fine-tuned on planning-like masks for the reward (not in the paper)
    epochs: 200
    batch_size: 32
    lr: 1.0e-4
    weight_decay: 0.05
    warmup_epochs: 5
    checkpoint_every: 20
    seed: 1
    spacings: [4, 8, 16, null] # static spacings drawn per training mask (null = no static sensors)
    n_uavs: [1, 4]             # UAVs drawn per training mask, at random cells
  planning:                    # Section V-B
    n_uavs: 4                  # M_d
    static_spacing: 16         # cells between static sensors (null = none)
    init_positions: null       # null: the 2 x 2 formation around the centre, 4 cells apart
    max_move: 2                # cells per axis per slot
    uav_footprint: 3           # a UAV senses 3 x 3 cells
    static_footprint: 1        # a static sensor senses its own cell
    history: 4                 # K past slots in the observations (not stated in the paper)
    reward_offset: 30.0        # reward = 30 - E_t
    reward_reconstructor: tuned  # the reward's reconstructor: stage1 (Table II RecMAE, the paper's), tuned, tps, kriging
    repeats: 5                 # repeats for the cumulative MSE
    seed: 0
  evaluation:
    sensing_ratios: [0.10, 0.05, 0.03]   # ρ of Table II
    mask_seeds: [0, 1, 2]      # every method sees the same random sensor positions per seed
    batch_size: 16
    pykrige_slots: 8           # slots on which pykrige (frame by frame) checks and times batched kriging

cpu:
  recmae:                      # sized by measurement (notebook 03, results/tables/03_recmae_size_timing.md)
    embed_dim: 64
    encoder_layers: 4
    decoder_layers: 2
    heads: 4
    epochs: 34                 # 33 s per epoch measured on 2 cores: 34 epochs fit the 20-minute budget
    batch_size: 4              # small batches: more optimiser steps for the same compute
    lr: 1.0e-3
    warmup_epochs: 2
    checkpoint_every: 5
  ae:
    epochs: 30                 # 28.5 s per epoch measured on 2 cores: ~14 minutes
    batch_size: 8
    warmup_epochs: 1
    checkpoint_every: 3
  planning_rec:
    epochs: 8                  # fine-tuning from the Table II checkpoint, ~4.5 minutes
    batch_size: 4
    lr: 5.0e-4
    warmup_epochs: 1
    checkpoint_every: 1

smoke:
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
  planning_rec:
    epochs: 1
    batch_size: 8
    warmup_epochs: 0
    checkpoint_every: 1
  planning:
    repeats: 2
  recmae:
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
  evaluation:
    mask_seeds: [0]
    batch_size: 8
    pykrige_slots: 1
