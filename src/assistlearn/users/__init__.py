"""User cognitive models, user profiles, and the Gymnasium environment."""

from .env import AssistanceEnv
from .model import UserModel
from .profile import Profile, bundled_profiles, load_profile

__all__ = ["AssistanceEnv", "Profile", "UserModel", "bundled_profiles", "load_profile"]
