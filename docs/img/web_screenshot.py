#!/usr/bin/env python
"""Take docs/img/web.png: the web app in Chromium (Playwright) over a study's repository.

    .venv/bin/python docs/img/web_screenshot.py out/study/behaviors.db

Adds a caregiver account ``screenshot`` if the repository has none by that name, serves
the app on a free loopback port and photographs a demonstration's page.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tests"))
from web_support import chromium, config, running_server  # noqa: E402

from assistlearn.repository import Repository  # noqa: E402
from assistlearn.repository.site import account_hash  # noqa: E402
from assistlearn.web.security import create_account  # noqa: E402

PASSWORD = "screenshot-password"


def main(db: str) -> None:
    with Repository(db) as repo:
        if account_hash(repo, "screenshot") is None:
            create_account(repo, "screenshot", "caregiver", PASSWORD, who="docs/img/web_screenshot.py")
        demo = repo.demonstrations(usable=True, labeled=True, behavior="instruct_next_step")[0]
    out = Path(__file__).with_name("web.png")
    with running_server(config(Path(db))) as url, chromium() as browser:
        page = browser.new_page(base_url=url, viewport={"width": 1200, "height": 900})
        page.goto("/login")
        page.fill("input[name=name]", "screenshot")
        page.fill("input[name=password]", PASSWORD)
        page.click("form[action='/login'] button")
        page.wait_for_url("**/demos")
        page.goto(f"/demos/{demo.id}")
        page.wait_for_selector("#replay")
        page.evaluate("() => new Promise(r => { const i = document.querySelector('#replay');"
                      " i.complete ? r() : i.onload = r; })")
        page.screenshot(path=str(out), full_page=False)
    print(out)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "out/study/behaviors.db")
