"""The web app: the sign-in pages, and the assembly of every page's router.

:func:`create_app` builds a FastAPI app over one behavior repository; :func:`serve`
runs it with uvicorn. Pages are rendered on the server with Jinja2 (autoescaped:
text from the data is always shown as text) and made lively with htmx, which is
shipped in the package (``static/htmx.min.js``): the app needs no network beyond
the one between the browser and the server.
"""

from __future__ import annotations

import contextlib
from pathlib import Path

from fastapi import APIRouter, FastAPI, Request
from fastapi.responses import HTMLResponse, PlainTextResponse, RedirectResponse, Response
from fastapi.staticfiles import StaticFiles
from fastapi.templating import Jinja2Templates
from starlette.concurrency import run_in_threadpool
from starlette.middleware.sessions import SessionMiddleware

from .._files import private_folder
from ..activities import load_activity
from ..errors import AssistlearnError
from ..repository import Repository
from ..repository.site import possible_name
from . import admin as admin_pages, coverage, demos, live, residents, security, study, teach
from .config import WebConfig
from .pages import Site, protected, site
from .pending import PendingUploads, start
from .security import SAFE_METHODS, BodyLimit, Forbidden, NotSignedIn, check_csrf
from .study_jobs import JobStore

HERE = Path(__file__).parent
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
    if not possible_name(name):  # no account has it: neither kept by the throttle nor shown again
        return s.page(request, "login.html", 401, error="Wrong name or password.")
    throttle = s.config.throttle
    wait = throttle.wait(name)
    if wait > 0:
        return s.page(request, "login.html", 429, error=f"Too many wrong passwords: try again in {wait:.0f} s.",
                      name=name)
    # The hash takes a tenth of a second of one core: in a worker thread, so other pages go on meanwhile.
    account = await run_in_threadpool(security.verify, s.repo, name, password)
    if account is None:
        throttle.failed(name)
        return s.page(request, "login.html", 401, error="Wrong name or password.", name=name)
    throttle.succeeded(name)
    request.session.clear()  # a new session on sign-in: a token planted before it is worthless
    request.session["account"] = account.name
    request.session["sid"] = security.new_sid()
    return RedirectResponse("/", status_code=303)


home = protected()


@home.get("/")
def index() -> RedirectResponse:
    return RedirectResponse("/demos", status_code=303)


@home.post("/logout")
def logout(request: Request) -> RedirectResponse:
    site(request).config.signed_out.end(str(request.session.get("sid")))  # a copy of the cookie is signed out too
    request.session.clear()
    return RedirectResponse("/login", status_code=303)


def routers() -> list[APIRouter]:
    """Every router of the app: the sign-in's (public), then the pages' (all protected)."""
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
    uploads = PendingUploads(work / "uploads", work / "recordings")
    start(uploads, repo)  # finish what a stopped server left half answered, then find its orphans
    app.state.site = Site(config, repo, load_activity(config.activity), work, templates, JobStore(work / "studies"),
                          uploads)
    app.add_middleware(SessionMiddleware, secret_key=config.secret, session_cookie="assistlearn_session",
                       max_age=int(config.signed_out.hours * 3600), same_site="strict", https_only=config.secure_cookies)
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
        s = site(request)  # the one-line message the command line prints, as a page shows it
        return s.page(request, "error.html", 400, message=s.told(exc))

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
