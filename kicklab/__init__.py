"""kicklab: learn, measure and compare kicks of a simulated NAO with toes on PyBullet.

Importing kicklab registers its gymnasium ids (``kicklab/NAOToe-Straight-v0`` and the
others of ``kicklab.registry.ENV_IDS``); no physics loads until an env is made.
"""

__version__ = "0.1.0"

from kicklab.registry import register_envs  # noqa: E402

register_envs()
