"""User cognitive models, user profiles, and the Gymnasium environment."""

from .drift import Phase, PhaseInForce, applying_phases, build_phases, phase_at, phase_in_force, phases_met
from .env import AssistanceEnv
from .model import UserModel, preference_groups
from .population import KINDS, bundled_population, generate_profiles, write_population
from .profile import DriftEntry, Profile, bundled_profiles, load_profile, resolve_users

__all__ = [
    "KINDS",
    "AssistanceEnv",
    "DriftEntry",
    "Phase",
    "PhaseInForce",
    "Profile",
    "UserModel",
    "applying_phases",
    "build_phases",
    "bundled_population",
    "bundled_profiles",
    "generate_profiles",
    "load_profile",
    "phase_at",
    "phase_in_force",
    "phases_met",
    "preference_groups",
    "resolve_users",
    "write_population",
]
