"""Activity models: steps, behaviors and the state encoding, loaded from data files."""

from .loader import activity_path, bundled_activities, load_activity
from .model import Activity, Behavior, DemonstratedBehavior, Rule, Scenario, Step

__all__ = [
    "Activity",
    "Behavior",
    "DemonstratedBehavior",
    "Rule",
    "Scenario",
    "Step",
    "activity_path",
    "bundled_activities",
    "load_activity",
]
