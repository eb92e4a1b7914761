"""Planner configs for tests: the cpu profile's `planner_training` (what a run of the main pipeline trains with),
MADP's variant and seed 0, with a test's own values on top."""
from laeutils.core.params import resolve_profile
from laeutils.planning.maddpg import MADDPGConfig

CPU_TRAINING = resolve_profile("cpu")["planner_training"]


def planner_config(encoder: str = "attention", actor_head: str = "diffusion", seed: int = 0, **kw) -> MADDPGConfig:
    """A MADDPGConfig: `kw` replace the cpu profile's planner_training values."""
    return MADDPGConfig.of(CPU_TRAINING, encoder=encoder, actor_head=actor_head, seed=seed, **kw)
