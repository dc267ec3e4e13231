"""The study as a background job (the pipeline of `assistlearn study`, small), and the coverage page."""

from __future__ import annotations

import re
import time

import pytest
from starlette.testclient import TestClient

from assistlearn.repository import Repository
from assistlearn.repository.review import coverage
from assistlearn.repository.site import audit_log
from assistlearn.web import create_app
from web_support import build_repository, config, sign_in

HX = {"HX-Request": "true"}


@pytest.fixture
def db(tmp_path):
    return build_repository(tmp_path)


def test_a_study_job_shows_its_progress_and_report(db):
    with TestClient(create_app(config(db))) as client:
        csrf = sign_in(client)
        form = {"users": "user1", "episodes": "20", "runs": "1", "demonstrators": "3", "seed": "0", "csrf": csrf}
        started = client.post("/study", data=form, follow_redirects=False)
        assert started.status_code == 303
        url = started.headers["location"]
        stages = set()
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline:
            fragment = client.get(url, headers=HX).text
            if 'id="done"' in fragment or 'id="failed"' in fragment:
                break
            stages.update(re.findall(r"<p>Stage \d+: ([^<]+)</p>", fragment))
            assert "<progress" in fragment
            time.sleep(0.3)
        assert 'id="done"' in fragment, fragment
        assert stages  # the bar moved through the pipeline's stages
        assert client.post("/study", data={**form, "episodes": "5"}).status_code == 400
        report = client.get(f"{url}/report")
        assert report.status_code == 200 and "figures/figure9_steps.png" in report.text
        assert client.get(f"{url}/figures/figure9_steps.png").content[:4] == b"\x89PNG"
        assert client.get(f"{url}/figures/..%2Fresults.json").status_code == 404
    with Repository(db) as repo:
        assert [e.action for e in audit_log(repo)][0] == "study.start"


def test_the_coverage_page_counts_what_the_repository_has(db):
    with Repository(db) as repo:
        counts = coverage(repo, "tea-making")
    with TestClient(create_app(config(db))) as client:
        sign_in(client)
        page = client.get("/coverage").text
    table = page.split('id="coverage"')[1].split("</table>")[0]
    cells = [int(n) for n in re.findall(r"<td>(\d+)</td>", table)]
    assert sum(cells) == sum(counts.values()) and len(table.split("<tr>")) - 2 == len({k[:3] for k in counts})
