"""socialpoint: developmental emergence of pointing and words around a shared pybullet table.

The environment is a PettingZoo parallel env::

    import socialpoint
    env = socialpoint.parallel_env(robots=2, humans=1, vision="project")
    obs, infos = env.reset(seed=0)
"""

from socialpoint.env import SocialPointEnv, parallel_env

__all__ = ["SocialPointEnv", "parallel_env"]
__version__ = "0.1.0"
