"""The web app: its settings, the sign-in pages, and the assembly of every page's router.

:func:`create_app` builds a FastAPI app over one behavior repository; :func:`serve`
runs it with uvicorn. Pages are rendered on the server with Jinja2 (autoescaped:
text from the data is always shown as text) and made lively with htmx, which is
shipped in the package (``static/htmx.min.js``): the app needs no network beyond
the one between the browser and the server.
"""

from __future__ import annotations

import contextlib
import secrets
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fastapi import APIRouter, Depends, FastAPI, Request
from fastapi.responses import HTMLResponse, PlainTextResponse, RedirectResponse, Response
from fastapi.staticfiles import StaticFiles
from fastapi.templating import Jinja2Templates
from starlette.middleware.sessions import SessionMiddleware

from .._files import private_folder
from ..activities import Activity, load_activity
from ..errors import AssistlearnError, UsageError
from ..repository import Repository
from ..repository.site import Account, account_hash
from . import security
from .security import SAFE_METHODS, BodyLimit, Forbidden, NotSignedIn, Throttle, check_csrf, csrf_token

HERE = Path(__file__).parent
LOOPBACK = ("127.0.0.1", "localhost", "::1")
SESSION_HOURS = 8
"""A sign-in lasts a working shift."""


@dataclass
class WebConfig:
    """Settings of ``assistlearn serve``."""

    db: str = "out/study/behaviors.db"
    """The behavior repository: a file or an SQLAlchemy URL."""
    work: Path | None = None
    """Folder for live sessions (its ``behaviors.db`` must be ``db``), study jobs and the media
    cache; ``None``: the folder of ``db`` when it is a file."""
    activity: str = "tea-making"
    """The activity taught and assisted: a bundled name or an activity YAML file."""
    host: str = "127.0.0.1"
    """The address to listen on; cookies are marked Secure unless it is the loopback."""
    port: int = 8000
    upload_limit: int = 50_000_000
    """The largest request body, in bytes (a recorded session's files together)."""
    secret: str = field(default_factory=lambda: secrets.token_urlsafe(32), repr=False)
    """Signs the session cookies; a new one per start signs everyone out."""
    throttle: Throttle = field(default_factory=Throttle)
    page_size: int = 50
    """Rows per page of the demonstrations list."""

    @property
    def secure_cookies(self) -> bool:
        return self.host not in LOOPBACK

    def work_folder(self) -> Path:
        if self.work is not None:
            return Path(self.work)
        if "://" in self.db:
            return Path("out/web")
        return Path(self.db).expanduser().resolve().parent


@dataclass
class Site:
    """What every page shares: the settings, the open repository, the activity, the templates."""

    config: WebConfig
    repo: Repository
    activity: Activity
    work: Path
    templates: Jinja2Templates
    jobs: dict[str, Any] = field(default_factory=dict)
    """Running and finished background jobs (live sessions, studies) by id."""

    def page(self, request: Request, template: str, status_code: int = 200, **context: Any) -> HTMLResponse:
        """Render ``template`` with the signed-in account and the CSRF token."""
        context = {"account": getattr(request.state, "account", None), "csrf": csrf_token(request),
                   "activity": self.activity, **context}
        return self.templates.TemplateResponse(request, template, context, status_code=status_code)

    def job(self, kind: str, id: str, missing: str) -> Any:
        """The job of ``kind`` (``"live"``, ``"teach"``, ``"study"``) called ``id``; UsageError(``missing``) if none."""
        found = self.jobs.get((kind, id))
        if found is None:
            raise UsageError(missing)
        return found

    def jobs_of(self, kind: str) -> list[Any]:
        """Every job of ``kind``, oldest first."""
        return [job for (k, _), job in self.jobs.items() if k == kind]

    def cache(self, *parts: str) -> Path:
        """A private folder under the work folder for generated media."""
        return private_folder(self.work.joinpath(".web", *parts))


def site(request: Request) -> Site:
    return request.app.state.site


async def signed_in(request: Request) -> Account:
    """The signed-in account (a dependency of every page but the sign-in); checks CSRF on changes."""
    name = request.session.get("account")
    found = None if not isinstance(name, str) else account_hash(site(request).repo, name)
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


public = APIRouter()


@public.get("/login", response_class=HTMLResponse)
def login_page(request: Request) -> HTMLResponse:
    return site(request).page(request, "login.html")


@public.post("/login")
async def login(request: Request) -> Response:
    await check_csrf(request)
    form = await request.form()
    name, password = str(form.get("name", "")), str(form.get("password", ""))
    s = site(request)
    throttle = s.config.throttle
    wait = throttle.wait(name)
    if wait > 0:
        return s.page(request, "login.html", 429, error=f"Too many wrong passwords: try again in {wait:.0f} s.",
                      name=name)
    account = security.verify(s.repo, name, password)
    if account is None:
        throttle.failed(name)
        return s.page(request, "login.html", 401, error="Wrong name or password.", name=name)
    throttle.succeeded(name)
    request.session.clear()  # a new session on sign-in: a token planted before it is worthless
    request.session["account"] = account.name
    return RedirectResponse("/", status_code=303)


home = protected()


@home.get("/")
def index() -> RedirectResponse:
    return RedirectResponse("/demos", status_code=303)


@home.post("/logout")
def logout(request: Request) -> RedirectResponse:
    request.session.clear()
    return RedirectResponse("/login", status_code=303)


def routers() -> list[APIRouter]:
    """Every router of the app: the sign-in's (public), then the pages' (all protected)."""
    from . import admin as admin_pages, coverage, demos, live, residents, study, teach

    return [public, home, demos.router, coverage.router, teach.router, residents.router, live.router, study.router,
            admin_pages.router]


def create_app(config: WebConfig) -> FastAPI:
    """The web app over ``config.db`` (opened once, kept open while the app runs)."""
    repo = Repository(config.db)
    work = private_folder(config.work_folder())
    templates = Jinja2Templates(directory=str(HERE / "templates"))
    @contextlib.asynccontextmanager
    async def lifespan(_app: FastAPI):
        yield
        repo.close()

    app = FastAPI(title="assistlearn", docs_url=None, redoc_url=None, openapi_url=None, lifespan=lifespan)
    app.state.site = Site(config, repo, load_activity(config.activity), work, templates)
    app.add_middleware(SessionMiddleware, secret_key=config.secret, session_cookie="assistlearn_session",
                       max_age=SESSION_HOURS * 3600, same_site="strict", https_only=config.secure_cookies)
    app.add_middleware(BodyLimit, limit=config.upload_limit)
    app.mount("/static", StaticFiles(directory=str(HERE / "static")), name="static")
    for router in routers():
        app.include_router(router)

    @app.exception_handler(NotSignedIn)
    async def _not_signed_in(request: Request, exc: NotSignedIn) -> Response:
        if request.method in SAFE_METHODS and "hx-request" not in request.headers:
            return RedirectResponse("/login", status_code=303)
        return PlainTextResponse("401: sign in first\n", status_code=401)

    @app.exception_handler(Forbidden)
    async def _forbidden(request: Request, exc: Forbidden) -> Response:
        return PlainTextResponse(f"403: {exc}\n", status_code=403)

    @app.exception_handler(AssistlearnError)
    async def _user_error(request: Request, exc: AssistlearnError) -> Response:
        # The one-line message the command line prints, on the page.
        return site(request).page(request, "error.html", 400, message=str(exc))

    @app.middleware("http")
    async def _headers(request: Request, call_next) -> Response:
        response = await call_next(request)
        response.headers.setdefault("Content-Security-Policy",
                                    "default-src 'self'; img-src 'self' data:; media-src 'self'; frame-ancestors 'none'")
        response.headers.setdefault("X-Content-Type-Options", "nosniff")
        response.headers.setdefault("Referrer-Policy", "same-origin")
        return response

    return app


def serve(config: WebConfig) -> None:
    """Run the app with uvicorn until interrupted."""
    import uvicorn

    uvicorn.run(create_app(config), host=config.host, port=config.port, log_level="info")
