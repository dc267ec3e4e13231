"""The caregivers' web app: teach, review, follow each resident, run a session from a browser.

``assistlearn serve`` (:func:`~assistlearn.web.app.serve`) runs it over a behavior
repository. Every page calls the library functions the commands call: the
repository's queries, ``ingest session``'s reading and ``teach``'s import, ``assist``'s
session loop, the study's pipeline. See docs/web.md.
"""

from .app import create_app, serve
from .config import WebConfig

__all__ = ["WebConfig", "create_app", "serve"]
