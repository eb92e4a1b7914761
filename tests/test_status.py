"""`make status` (laeutils.pipeline.status): dvc status --json summarised by stage and reason."""
from laeutils.pipeline import status as S

STATUS = {  # the shape `dvc status --json` prints
    "recmae": [{"changed deps": {"laeutils/reconstruction/training.py": "modified",
                                 "params.yaml": {"recmae.epochs": "modified"}}},
               {"changed outs": {"data/recmae": "deleted"}}],
    "dataset": [{"changed outs": {"data/dataset": "not in cache"}}],
    "train_planner@madp-stage1-s0": [{"changed outs": {"data/planners/madp-stage1-s0": "deleted"}}],
    "train_planner@cnn-stage1-s0": [{"changed outs": {"data/planners/cnn-stage1-s0": "deleted"}}],
    "summary": [{"changed deps": {"results/metrics": "modified"}}, "changed command"],
    "training_seeds": [{"changed deps": {"notebooks/12_training_seeds.ipynb": "modified"}}],
}


def test_reasons_by_stage():
    c = S.classify(STATUS)
    assert c["recmae"] == ["code", "outputs missing", "params"]
    assert c["dataset"] == ["outputs missing"]
    assert c["summary"] == ["command", "inputs"]
    assert c["training_seeds"] == ["notebook"]


def test_the_summary_groups_stages_and_separates_not_built_from_stale():
    text = S.render(S.classify(STATUS))
    assert text.splitlines()[0] == "5 stage(s) of the main pipeline to run: `make repro`."
    assert "stale (code, command, inputs, params changed): recmae, summary" in text
    assert "not built (outputs missing, e.g. a fresh clone's data/): dataset, train_planner@… ×2" in text
    assert "studies (training_seeds)" in text and "`make studies`" in text
    assert S.render({}).startswith("Pipeline up to date")
