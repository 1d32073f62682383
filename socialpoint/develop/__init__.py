"""One robot's development (stages 1-3): training, frozen evaluation, report."""

from socialpoint.develop.evaluation import evaluate
from socialpoint.develop.run import DevelopmentOutcome, develop_one, run_develop
from socialpoint.develop.training import DevelopConfig, TrainingResult, make_env, train

__all__ = ["DevelopConfig", "DevelopmentOutcome", "TrainingResult", "develop_one", "evaluate",
           "make_env", "run_develop", "train"]
