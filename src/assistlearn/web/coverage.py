"""placeholder"""
from .app import protected

router = protected()
