"""assistlearn: learn assistive robot behaviors from caregiver demonstrations and
personalize them to one user's cognition.

Importing the package registers the Gymnasium environments
``assistlearn/TeaMaking-v0`` and ``assistlearn/Assistance-v0``.
"""

from ._registration import register_envs

__version__ = "0.1.0"

register_envs()
