"""Who may do what: passwords, sign-in throttling, the signed-in account, CSRF tokens, upload limits.

- Passwords are hashed with argon2id (:mod:`argon2`, memory-hard); only the hash is stored
  (:mod:`assistlearn.repository.site`).
- Repeated wrong passwords for one account name slow its sign-in down: after
  :attr:`Throttle.free` failures each further attempt must wait twice as long as the last
  (``base`` seconds, doubling, at most ``cap``), even with the right password.
- The session is a cookie signed with the server's secret (Starlette's ``SessionMiddleware``
  over :mod:`itsdangerous`): HttpOnly, SameSite=Strict, and Secure unless the server
  listens on the loopback address only.
- Every request that changes something (any method but GET and HEAD) carries the
  session's CSRF token, in the ``csrf`` form field or the ``X-CSRF-Token`` header (htmx).
- A request body over the upload limit is refused with 413 before any of it is kept.
"""

from __future__ import annotations

import hmac
import secrets
import threading
import time
from dataclasses import dataclass, field

from argon2 import PasswordHasher
from argon2.exceptions import InvalidHashError, VerificationError
from starlette.requests import Request
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from ..errors import UsageError
from ..repository import Repository
from ..repository.site import Account, account_hash, add_account, check_name, set_password_hash

HASHER = PasswordHasher()
"""argon2id with argon2-cffi's recommended parameters (RFC 9106's second choice)."""
MIN_PASSWORD = 8
"""The shortest password an account may have."""
SAFE_METHODS = ("GET", "HEAD")
CSRF_FIELD = "csrf"
CSRF_HEADER = "x-csrf-token"


class NotSignedIn(Exception):
    """The request has no signed-in account (the app answers with the sign-in page or 401)."""


class Forbidden(Exception):
    """The signed-in account may not do this (a caregiver on an admin page), or the CSRF token is wrong."""


def hash_password(password: str) -> str:
    """The argon2id hash of ``password``; UsageError if it is shorter than :data:`MIN_PASSWORD`."""
    if not isinstance(password, str) or len(password) < MIN_PASSWORD:
        raise UsageError(f"a password has at least {MIN_PASSWORD} characters")
    return HASHER.hash(password)


def create_account(repo: Repository, name: str, role: str, password: str, *, who: str) -> Account:
    """Hash ``password`` and store the account (audited as made by ``who``)."""
    check_name(name)
    return add_account(repo, name, role, hash_password(password), who=who)


def verify(repo: Repository, name: str, password: str) -> Account | None:
    """The account if ``password`` is its password, else ``None`` (also for an unknown name).

    ``name`` in any case names the account (:func:`~assistlearn.repository.site.account_hash`). An
    unknown name costs one hash too, so the answer's time does not tell which names exist.
    """
    found = account_hash(repo, name)
    stored = found[1] if found is not None else _DUMMY_HASH
    try:
        HASHER.verify(stored, password)
    except (VerificationError, InvalidHashError):
        return None
    if found is None:
        return None
    if HASHER.check_needs_rehash(stored):
        set_password_hash(repo, found[0].name, HASHER.hash(password))
    return found[0]


_DUMMY_HASH = HASHER.hash(secrets.token_hex(16))


@dataclass
class Throttle:
    """Failed sign-ins per account name, and when the next attempt is allowed (module docstring).

    A name is counted regardless of case (``str.casefold``), as it names its account: ``Ada``,
    ``ADA`` and ``ada`` are one name, and do not each get :attr:`free` failures.
    Kept in the server's memory: a restart forgets it, as it forgets the sessions.
    """

    free: int = 3
    """Failures after which every attempt must wait (the docs' "after three failures")."""
    base: float = 1.0
    """Seconds to wait after the ``free``-th failure; doubles with each failure after."""
    cap: float = 300.0
    """The longest wait, in seconds."""
    most: int = 100_000
    """Names kept at the most: past it, those with no wait pending are forgotten (a spray of
    made-up names must not grow the server's memory without end)."""
    _failures: dict[str, tuple[int, float]] = field(default_factory=dict)
    _lock: threading.Lock = field(default_factory=threading.Lock)

    def wait(self, name: str) -> float:
        """Seconds until ``name`` may try again (0 if now)."""
        with self._lock:
            _, until = self._failures.get(name.casefold(), (0, 0.0))
        return max(0.0, until - time.monotonic())

    def failed(self, name: str) -> None:
        name = name.casefold()
        with self._lock:
            n, _ = self._failures.get(name, (0, 0.0))
            n += 1
            delay = 0.0 if n < self.free else min(self.cap, self.base * 2.0 ** (n - self.free))
            now = time.monotonic()
            self._failures[name] = (n, now + delay)
            if len(self._failures) > self.most:
                self._failures = {k: v for k, v in self._failures.items() if v[1] > now}

    def succeeded(self, name: str) -> None:
        with self._lock:
            self._failures.pop(name.casefold(), None)


def csrf_token(request: Request) -> str:
    """The session's CSRF token, made on first use."""
    token = request.session.get(CSRF_FIELD)
    if not token:
        token = request.session[CSRF_FIELD] = secrets.token_urlsafe(32)
    return token


async def check_csrf(request: Request) -> None:
    """Raise :class:`Forbidden` unless a changing request carries the session's CSRF token."""
    if request.method in SAFE_METHODS:
        return
    expected = request.session.get(CSRF_FIELD)
    given = request.headers.get(CSRF_HEADER)
    if given is None and request.headers.get("content-type", "").startswith(
            ("application/x-www-form-urlencoded", "multipart/form-data")):
        given = (await request.form()).get(CSRF_FIELD)
    if not expected or not isinstance(given, str) or not hmac.compare_digest(expected, given):
        raise Forbidden("the form's security token is missing or out of date: reload the page and try again")


class BodyLimit:
    """ASGI middleware: refuse a request whose body is over ``limit`` bytes with 413.

    A declared ``Content-Length`` over the limit is refused before reading; a body
    that grows past it while read (chunked) stops the request there.
    """

    def __init__(self, app: ASGIApp, limit: int) -> None:
        self.app, self.limit = app, limit

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        declared = dict(scope["headers"]).get(b"content-length")
        if declared is not None and (not declared.isdigit() or int(declared) > self.limit):
            await _too_large(send, self.limit)
            return
        seen = 0

        async def limited() -> Message:
            nonlocal seen
            message = await receive()
            if message["type"] == "http.request":
                seen += len(message.get("body", b""))
                if seen > self.limit:
                    raise _TooLarge()
            return message

        try:
            await self.app(scope, limited, send)
        except _TooLarge:
            await _too_large(send, self.limit)


class _TooLarge(Exception):
    pass


async def _too_large(send: Send, limit: int) -> None:
    body = f"413: the upload is over the limit of {limit // 1_000_000} MB; nothing was kept\n".encode()
    await send({"type": "http.response.start", "status": 413,
                "headers": [(b"content-type", b"text/plain; charset=utf-8"), (b"content-length", str(len(body)).encode())]})
    await send({"type": "http.response.body", "body": body})


@dataclass
class SignedOut:
    """The sessions signed out before their cookie expires (``sid`` -> when the cookie would).

    A session is a signed cookie, which the server cannot take back: signing out remembers its
    ``sid`` until then, so a copy of the cookie (a shared care-home computer) no longer signs in.
    Kept in the server's memory, as :class:`Throttle` is: a restart with a new secret signs
    everyone out anyway.
    """

    hours: float = 8.0
    """How long a cookie is valid: how long its ``sid`` is remembered."""
    _ended: dict[str, float] = field(default_factory=dict)
    _lock: threading.Lock = field(default_factory=threading.Lock)

    def end(self, sid: str) -> None:
        now = time.monotonic()
        with self._lock:
            self._ended = {k: until for k, until in self._ended.items() if until > now}
            self._ended[sid] = now + self.hours * 3600

    def ended(self, sid: str) -> bool:
        with self._lock:
            return sid in self._ended


def new_sid() -> str:
    """The id of a new session (put in its cookie at sign-in)."""
    return secrets.token_urlsafe(18)
