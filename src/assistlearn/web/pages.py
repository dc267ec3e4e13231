"""What every page module shares: the site (settings, repository, templates, jobs), the signed-in
account as a dependency, and protected routers. The pages import this module, never the app."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fastapi import APIRouter, Depends, Request
from fastapi.responses import HTMLResponse
from fastapi.templating import Jinja2Templates

from .._files import private_folder
from .._text import printable
from ..activities import Activity
from ..errors import UsageError
from ..repository import Repository
from ..repository.site import Account, account_hash
from .config import WebConfig
from .pending import PendingUploads
from .security import Forbidden, NotSignedIn, check_csrf, csrf_token
from .study_jobs import JobStore


@dataclass
class Site:
    """What every page shares: the settings, the open repository, the activity, the templates, the jobs."""

    config: WebConfig
    repo: Repository
    activity: Activity
    work: Path
    templates: Jinja2Templates
    studies: JobStore
    """The study jobs, kept in the work folder's ``studies``."""
    uploads: PendingUploads
    """The uploaded recordings waiting for accept, redo or skip, kept in the work folder's ``uploads``."""
    jobs: dict[tuple[str, str], Any] = field(default_factory=dict)
    """What waits for a caregiver's clicks in this server's memory, by kind and id: running live
    sessions."""

    def page(self, request: Request, template: str, status_code: int = 200, **context: Any) -> HTMLResponse:
        """Render ``template`` with the signed-in account and the CSRF token."""
        context = {"account": getattr(request.state, "account", None), "csrf": csrf_token(request),
                   "activity": self.activity, **context}
        return self.templates.TemplateResponse(request, template, context, status_code=status_code)

    def job(self, kind: str, id: str, missing: str) -> Any:
        """The job of ``kind`` (``"live"``) called ``id``; UsageError(``missing``) if none."""
        found = self.jobs.get((kind, id))
        if found is None:
            raise UsageError(missing)
        return found

    def jobs_of(self, kind: str) -> list[Any]:
        """Every job of ``kind``, oldest first."""
        return [job for (k, _), job in self.jobs.items() if k == kind]

    def told(self, message: object) -> str:
        """A line the command line prints (an error, a warning), as a page shows it: the server's own
        folders named within its work folder (a caregiver's browser is told no path of the server's
        disk), and control characters (a NUL in the address) shown escaped."""
        text = str(message)
        for work in dict.fromkeys((self.work.resolve(), self.work.absolute(), self.work)):
            text = text.replace(f"{work}{os.sep}", "")
        return printable(text)

    def cache(self, *parts: str) -> Path:
        """A private folder under the work folder for generated media."""
        return private_folder(self.work.joinpath(".web", *parts))


def site(request: Request) -> Site:
    return request.app.state.site


async def signed_in(request: Request) -> Account:
    """The signed-in account (a dependency of every page but the sign-in); checks CSRF on changes."""
    name, sid = request.session.get("account"), request.session.get("sid")
    if not isinstance(name, str) or not isinstance(sid, str) or site(request).config.signed_out.ended(sid):
        raise NotSignedIn()
    found = account_hash(site(request).repo, name)
    if found is None:
        raise NotSignedIn()
    await check_csrf(request)
    request.state.account = found[0]
    return found[0]


async def admin(request: Request, account: Account = Depends(signed_in)) -> Account:
    """The signed-in account, if it is an admin's."""
    if not account.admin:
        raise Forbidden("this page is for admin accounts")
    return account


def protected(prefix: str = "", *, admin_only: bool = False) -> APIRouter:
    """A router whose every route needs a signed-in account (an admin's, with ``admin_only``)."""
    return APIRouter(prefix=prefix, dependencies=[Depends(admin if admin_only else signed_in)])
