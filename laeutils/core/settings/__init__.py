"""The parameter sections: each setting's type, rule, unit, source and meaning in one place.

One frozen dataclass per section of `params.yaml` (`Grid`, `Channel`, …, `PlannerTraining`, `PlannerRun` for an
entry of `planner_runs`). A field's annotation is its type; its `setting(...)` metadata holds the rule, the words
for what is allowed, the unit, where the value comes from (the paper or ours) and its meaning. From these come the
checks of `laeutils.core.params.validate`, the config objects the code builds directly (`TrainConfig` is `Training`,
`MADDPGConfig` extends `PlannerLearning`) and docs/parameters.md (`python -m laeutils.core.params docs`). The values
themselves live in profiles.yaml only: no field has a default, except an optional key of a planner run.

Building a section checks it: a value of the wrong type or out of range raises `ParamError` naming
'section.key', the value and what is allowed; rules between keys of one section are its `rules()`, rules across
sections are `laeutils.core.params`'s.

    fields.py          the machinery: setting(...), the rules, the type check (conforms), Section
    world.py           run, grid, channel, mobility, dataset
    reconstruction.py  Training (the optimiser keys every trained model shares), recmae, recmae_tps, ae,
                       evaluation, planning_rec, recmae_scaling, training_seeds
    planning.py        planning, ablations, planning_settings
    planners.py        PlannerLearning, planner_training, an entry of planner_runs (PlannerRun)
"""
from laeutils.core.settings.fields import (  # noqa: F401 (the package's names)
    ABLATION_YARDSTICKS,
    DEVICES,
    FORMATION_NAMES,
    PLANNERS,
    PRECISIONS,
    REWARD_RECONSTRUCTORS,
    ParamError,
    Section,
    check,
    conforms,
    fail,
    hints,
    nonneg,
    one_of,
    section,
    setting,
    type_words,
)
from laeutils.core.settings.planners import PlannerLearning, PlannerRun, PlannerTraining  # noqa: F401
from laeutils.core.settings.planning import Ablations, Planning, PlanningSettings
from laeutils.core.settings.reconstruction import (  # noqa: F401
    Ae,
    Evaluation,
    PlanningRec,
    Recmae,
    RecmaeScaling,
    RecmaeTps,
    Training,
    TrainingSeeds,
)
from laeutils.core.settings.world import Channel, Dataset, Grid, Mobility, Run

SECTIONS = {c.name: c for c in (Run, Grid, Channel, Mobility, Dataset, Recmae, RecmaeTps, RecmaeScaling, TrainingSeeds, Ae,
                                Evaluation, PlanningRec, Planning, PlannerTraining, Ablations, PlanningSettings)}
"""section name -> its class, in the order of docs/parameters.md (planner_runs, a mapping of PlannerRun, after
planner_training)"""
DOCUMENTED = tuple(c for s in SECTIONS.values() for c in ((s, PlannerRun) if s is PlannerTraining else (s,)))
"""every section class as docs/parameters.md shows them: a planner run's keys after planner_training"""
