"""Admin-only pages: the accounts, and the audit log of every change."""

from __future__ import annotations

from fastapi import Depends, Request
from fastapi.responses import HTMLResponse, RedirectResponse

from ..repository.site import ROLES, Account, accounts, audit_log
from .pages import admin, protected, site
from .security import create_account

router = protected("/admin", admin_only=True)


@router.get("/accounts", response_class=HTMLResponse)
def account_list(request: Request) -> HTMLResponse:
    s = site(request)
    return s.page(request, "accounts.html", accounts=accounts(s.repo), roles=ROLES)


@router.post("/accounts")
async def account_add(request: Request, account: Account = Depends(admin)) -> RedirectResponse:
    form = await request.form()
    create_account(site(request).repo, str(form.get("name", "")), str(form.get("role", "")),
                   str(form.get("password", "")), who=account.name)
    return RedirectResponse("/admin/accounts", status_code=303)


@router.get("/audit", response_class=HTMLResponse)
def audit(request: Request) -> HTMLResponse:
    return site(request).page(request, "audit.html", entries=audit_log(site(request).repo))
