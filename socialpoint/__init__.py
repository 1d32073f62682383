"""socialpoint: developmental emergence of pointing and words around a shared pybullet table.

The environment is a PettingZoo parallel env::

    import socialpoint
    env = socialpoint.parallel_env(robots=2, humans=1, vision="project")
    obs, infos = env.reset(seed=0)

Importing ``socialpoint`` (or ``socialpoint.agents``) does not import pybullet; the
environment is loaded on first use of :func:`parallel_env` / :class:`SocialPointEnv`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

__all__ = ["SocialPointEnv", "parallel_env"]
__version__ = "0.1.0"

if TYPE_CHECKING:
    from socialpoint.env import SocialPointEnv, parallel_env


def __getattr__(name: str) -> Any:
    if name in __all__:
        from socialpoint import env

        return getattr(env, name)
    raise AttributeError(f"module 'socialpoint' has no attribute {name!r}")
