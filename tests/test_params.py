import copy

import pytest
import yaml

from laeutils.core import params as P


@pytest.mark.parametrize("profile", P.PROFILES)
def test_profiles_resolve_and_validate(profile):
    p = P.resolve_profile(profile)
    assert p["profile"] == profile
    assert P.grid_shape(p) == (64, 64)


def test_paper_profile_is_table_I():
    p = P.resolve_profile("paper")
    assert p["channel"]["h_sensor_m"] == 50 and p["channel"]["frequency_hz"] == 1.8e9
    assert (p["channel"]["n_los"], p["channel"]["n_nlos"]) == (2.2, 3.8)
    assert (p["channel"]["a_los"], p["channel"]["b_los"]) == (9.61, 0.16)
    assert p["channel"]["sigma_nlos_db"] == 6 and p["channel"]["d_corr_m"] == 50
    assert p["mobility"]["n_ues"] == [3, 5] and p["mobility"]["speed_mps"] == [1.0, 1.5]
    assert p["dataset"]["train_episodes"] * p["dataset"]["slots_per_episode"] == 1000
    assert p["dataset"]["test_episodes"] * p["dataset"]["slots_per_episode"] == 200
    rm = p["recmae"]
    assert (rm["encoder_layers"], rm["decoder_layers"], rm["heads"]) == (12, 12, 12)
    assert rm["patch_size"] == [2, 8, 8] and (rm["r_patch"], 1 - rm["train_sensing_ratio"]) == (0.75, 0.9)
    assert rm["epochs"] == 2000


def test_committed_params_yaml_is_valid():
    p = P.load()
    assert p["profile"] in P.PROFILES


def test_use_writes_a_loadable_file(tmp_path):
    out = tmp_path / "params.yaml"
    P.main(["use", "smoke", "--out", str(out)])
    assert P.load(out) == P.resolve_profile("smoke")


def _bad(params, section, key, value):
    p = copy.deepcopy(params)
    p[section][key] = value
    return p


@pytest.mark.parametrize("section,key,value,words", [
    ("dataset", "train_episodes", -3, "integer >= 1"),           # negative size
    ("dataset", "train_episodes", 2.5, "an integer"),             # wrong type
    ("dataset", "frames_per_slot", "16", "an integer"),           # wrong type
    ("grid", "cell_m", 0.0, "positive"),                          # zero size
    ("grid", "cell_m", 5.0, "divides grid.area_m"),               # H not an integer
    ("recmae", "patch_size", [2, 8, 7], "dividing the grid"),     # W not divisible by the patch
    ("recmae", "patch_size", [3, 8, 8], "frames_per_slot"),       # T not divisible by P_t
    ("recmae", "train_sensing_ratio", 0.0, "(0, 1]"),             # ratio outside (0, 1]
    ("recmae", "train_sensing_ratio", 1.5, "(0, 1]"),
    ("recmae", "r_patch", 1.0, "[0, 1)"),
    ("recmae", "embed_dim", 33, "divisible by recmae.heads"),
    ("recmae", "warmup_epochs", 5, "fewer than recmae.epochs"),
    ("mobility", "n_ues", [5, 3], "N_min <= N_max"),              # N_min > N_max
    ("mobility", "n_ues", [0, 3], "1 <= N_min"),
    ("mobility", "speed_mps", [1.5], "two numbers"),
    ("mobility", "turn_prob", 1.2, "[0, 1]"),
    ("evaluation", "sensing_ratios", [0.1, 0.0], "(0, 1]"),
    ("channel", "sigma_nlos_db", float("nan"), "a number"),
    ("run", "threads", True, "an integer"),
    ("planning", "static_spacing", 0, "integer >= 1"),
    ("planning", "static_spacing", "16", "an integer or null"),
    ("planning", "init_positions", [[0, 0]], "4 [row, col] cells"),           # wrong count for 4 UAVs
    ("planning", "init_positions", [[0, 0], [1, 1], [2, 2], [64, 3]], "inside the 64 x 64 grid"),
    ("planning", "uav_footprint", 2, "odd integer"),
    ("planning", "reward_reconstructor", "gp", "one of"),
    ("planning_rec", "spacings", [4, 0], "integers >= 1, or null"),
    ("planning_rec", "n_uavs", [3, 1], "0 <= min <= max"),
    ("ae", "warmup_epochs", 2, "fewer than ae.epochs"),
    ("recmae", "r_patch", 0.995, "at least one of the 64 tokens visible"),    # smoke: round(0.995·64) = 64 dropped
    ("evaluation", "sensing_ratios", [0.1, 0.05, 0.1], "without repeated values"),
    ("evaluation", "mask_seeds", [0, 0, 1], "without repeated values"),
    ("planning_rec", "spacings", [4, 4, None], "without repeated values"),
    ("planning", "static_spacing", 65, "at most 64"),
    ("planning", "max_move", 64, "at most 63"),
    ("planning", "uav_footprint", 65, "at most 64"),
    ("planning", "history", 11, "at most 10"),
    ("planning", "init_positions", "spiral", "'quadrants', 'centre', 'corners'"),   # an unknown formation
    ("planning", "init_positions", None, "a string or a list"),                    # null is no longer a formation
    ("planning", "floor_candidate_step", 0, "integer >= 1"),
    ("planner_training", "dim", 7, "even integer"),
    ("planner_training", "lr_decay_from", 1.0, "[0, 1)"),
    ("planner_training", "learning_starts", 10**6, "at most planner_training.buffer_size"),
    ("planner_training", "pool", 3, "dividing the 64 x 64 grid"),
    ("recmae_scaling", "embed_dims", [16, 17], "even widths divisible by recmae.heads"),
    ("recmae_scaling", "embed_dims", [16, 16], "without repeated values"),
    ("recmae_scaling", "epochs", [4], "at least two training budgets"),
    ("recmae_scaling", "fit_from_epochs", 2, "at most the second largest of recmae_scaling.epochs"),
    ("recmae_scaling", "warmup_fraction", 1.0, "[0, 1)"),
    ("training_seeds", "seeds", [1, 1], "without repeated values"),
    ("training_seeds", "seeds", [0, 1], "other than recmae.seed = 0"),
])
def test_bad_values_name_the_key(smoke_params, section, key, value, words):
    with pytest.raises(P.ParamError) as e:
        P.validate(_bad(smoke_params, section, key, value))
    msg = str(e.value)
    assert section in msg and words in msg
    assert repr(value) in msg or key in msg


def test_unknown_and_missing_keys(smoke_params):
    p = copy.deepcopy(smoke_params)
    p["dataset"]["train_episode"] = 3
    with pytest.raises(P.ParamError, match="'dataset.train_episode' = 3.*known key"):
        P.validate(p)
    p = copy.deepcopy(smoke_params)
    p["datset"] = {}
    with pytest.raises(P.ParamError, match="'datset'.*known section"):
        P.validate(p)
    p = copy.deepcopy(smoke_params)
    del p["channel"]["d_corr_m"]
    with pytest.raises(P.ParamError, match="channel.d_corr_m' is missing"):
        P.validate(p)
    with pytest.raises(P.ParamError, match="profile"):
        P.resolve_profile("gpu")


def test_a_patch_ratio_that_leaves_no_visible_token(smoke_params):
    p = copy.deepcopy(smoke_params)
    p["recmae"]["patch_size"] = [16, 64, 64]  # a single token: any r_patch > 0.5 drops it
    with pytest.raises(P.ParamError, match="at least one of the 1 tokens visible"):
        P.validate(p)


def test_duplicate_yaml_keys_and_a_missing_profile_are_errors(tmp_path, smoke_params):
    text = P.dump(smoke_params)
    (tmp_path / "params.yaml").write_text(text.replace("  threads: 2\n", "  threads: 2\n  threads: 8\n"))
    with pytest.raises(P.ParamError, match="'threads' appears twice"):
        P.load(tmp_path / "params.yaml")
    (tmp_path / "params.yaml").write_text(text.replace("profile: smoke\n", ""))
    with pytest.raises(P.ParamError, match="'profile' is missing"):
        P.load(tmp_path / "params.yaml")


def test_profile_override_of_unknown_key(tmp_path):
    spec = yaml.safe_load(open(P.project_root() / "profiles.yaml"))
    spec["smoke"]["dataset"]["n_episodes"] = 3
    path = tmp_path / "profiles.yaml"
    path.write_text(yaml.safe_dump(spec))
    with pytest.raises(P.ParamError, match="dataset.n_episodes"):
        P.resolve_profile("smoke", path)


def test_a_profile_drops_a_planner_run_with_null_and_only_a_run_that_exists():
    base = {"planner_runs": {"a-s0": {"seed": 0}, "b-s0": {"seed": 0}}, "dataset": {"seed": 1}}
    assert P.deep_merge(base, {"planner_runs": {"a-s0": None}}) == {"planner_runs": {"b-s0": {"seed": 0}},
                                                                    "dataset": {"seed": 1}}
    with pytest.raises(P.ParamError, match=r"planner_runs.c-s0.*a run of the base profile to drop.*\['a-s0', 'b-s0'\]"):
        P.deep_merge(base, {"planner_runs": {"c-s0": None}})
    smoke, cpu = (P.resolve_profile(p)["planner_runs"] for p in ("smoke", "cpu"))
    assert set(smoke) < set(cpu) and {"madp-u1-s0", "madp-sp4-s0"} <= set(smoke), "the seed experiments' runs stay"


def test_every_key_is_documented():
    doc = (P.project_root() / "docs" / "parameters.md").read_text()
    for section, keys in P.SCHEMA.items():
        assert f"## `{section}`" in doc
        for key in keys:
            assert f"`{key}`" in doc, f"{section}.{key} is missing from docs/parameters.md"


@pytest.mark.parametrize("field, value, words", [
    ("planner", "ppo", "one of ['madp', 'cnn_attention', 'cnn']"),
    ("reward", "oracle", "the reward reconstructor"),
    ("seed", -1, "integer >= 0"),
    ("n_uavs", 5, "at most 4 UAVs with planning.init_positions = 'quadrants'"),
    ("static_spacing", 0, "integer >= 1"),
])
def test_bad_planner_runs_name_the_run_and_field(smoke_params, field, value, words):
    p = copy.deepcopy(smoke_params)
    name = next(iter(p["planner_runs"]))
    p["planner_runs"][name][field] = value
    with pytest.raises(P.ParamError) as e:
        P.validate(p)
    assert f"planner_runs.{name}" in str(e.value) and words in str(e.value)


def test_planner_runs_are_complete_unique_and_well_named(smoke_params):
    p = copy.deepcopy(smoke_params)
    first, second = list(p["planner_runs"])[:2]
    p["planner_runs"][second] = dict(p["planner_runs"][first])
    with pytest.raises(P.ParamError, match=f"not already run as planner_runs.{first}"):
        P.validate(p)
    p = copy.deepcopy(smoke_params)
    del p["planner_runs"][first]["seed"]
    with pytest.raises(P.ParamError, match="a mapping with the keys"):
        P.validate(p)
    p = copy.deepcopy(smoke_params)
    p["planner_runs"][first]["lr"] = 0.1
    with pytest.raises(P.ParamError, match="optionally"):
        P.validate(p)
    p = copy.deepcopy(smoke_params)
    p["planner_runs"]["a b"] = p["planner_runs"].pop(first)
    with pytest.raises(P.ParamError, match="run names of letters"):
        P.validate(p)


def test_a_run_of_its_own_episodes_is_another_configuration_but_not_when_they_equal_the_default(smoke_params):
    p = copy.deepcopy(smoke_params)
    first = next(iter(p["planner_runs"]))
    default = p["planner_training"]["episodes"]
    p["planner_runs"]["longer"] = {**p["planner_runs"][first], "episodes": default + 1}
    P.validate(p)  # same settings, other episodes: a run of its own
    assert P.run_episodes(p, p["planner_runs"]["longer"]) == default + 1
    assert P.run_episodes(p, p["planner_runs"][first]) == default
    p["planner_runs"]["same"] = {**p["planner_runs"][first], "episodes": default}
    with pytest.raises(P.ParamError, match=f"not already run as planner_runs.{first}"):
        P.validate(p)
    p = copy.deepcopy(smoke_params)
    p["planner_runs"][first]["episodes"] = 0
    with pytest.raises(P.ParamError, match=f"planner_runs.{first}.episodes"):
        P.validate(p)


def test_params_yaml_writes_one_line_per_planner_run():
    text = P.dump(P.resolve_profile("cpu"))
    runs = text.split("planner_runs:\n")[1].split("\nablations:")[0].splitlines()
    assert len(runs) == len(P.resolve_profile("cpu")["planner_runs"])
    assert all(line.startswith("  ") and line.rstrip().endswith("}") for line in runs)
    import yaml
    assert yaml.safe_load(text)["planner_runs"] == P.resolve_profile("cpu")["planner_runs"]  # the round trip


def test_settings_and_ablation_parameters_are_checked(smoke_params):
    for section, key, value, words in (("planning_settings", "formations", ["centre", "centre"], "without repeated"),
                                       ("planning_settings", "formations", ["ring"], "formation names"),
                                       ("planning_settings", "uav_footprints", [4], "odd integers"),
                                       ("planning_settings", "max_moves", [64], "at most 63"),
                                       ("ablations", "test_episodes", 999, "at most dataset.test_episodes"),
                                       ("ablations", "planner", "ppo", "one of"),
                                       ("planning", "rewards", ["stage1", "stage1"], "without repeats"),
                                       ("planning", "rewards", ["tuned"], "holding stage1")):
        p = copy.deepcopy(smoke_params)
        p[section][key] = value
        with pytest.raises(P.ParamError, match=words) as e:
            P.validate(p)
        assert f"{section}.{key}" in str(e.value)


def test_lae_threads_overrides_run_threads_and_a_bad_value_is_named(smoke_params, monkeypatch):
    from laeutils.pipeline.runtime import threads_for

    monkeypatch.delenv("LAE_THREADS", raising=False)
    assert threads_for(smoke_params) == smoke_params["run"]["threads"]
    monkeypatch.setenv("LAE_THREADS", "1")
    assert threads_for(smoke_params) == 1
    for bad in ("0", "two", "-1"):
        monkeypatch.setenv("LAE_THREADS", bad)
        with pytest.raises(ValueError, match=f"LAE_THREADS='{bad}'"):
            threads_for(smoke_params)
