"""assistlearn: learn assistive robot behaviors from caregiver demonstrations and
personalize them to one user's cognition."""

__version__ = "0.1.0"
