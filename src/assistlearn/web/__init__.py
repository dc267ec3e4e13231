"""The caregivers' web app: teach, review, follow each resident, run a session from a browser.

``assistlearn serve`` (:func:`~assistlearn.web.app.serve`) runs it over a behavior
repository. Every page calls the library functions the commands call: the
repository's queries, ``ingest session``'s reading and ``teach``'s import, ``assist``'s
session loop, the study's pipeline. See docs/web.md.
"""

__all__ = ["WebConfig", "create_app", "serve"]


def __getattr__(name: str):
    # Imported when first asked for: a command that needs one module of the package (``accounts
    # add`` needs .security) does not load the whole app and the study's pipeline (3 s).
    if name in ("create_app", "serve"):
        from . import app

        return getattr(app, name)
    if name == "WebConfig":
        from .config import WebConfig

        return WebConfig
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
