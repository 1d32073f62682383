"""One robot's development (stages 1-3): training, frozen evaluation, report."""

from socialpoint.develop.evaluation import evaluate
from socialpoint.develop.training import DevelopConfig, TrainingResult, make_env, train

__all__ = ["DevelopConfig", "TrainingResult", "evaluate", "make_env", "train"]
