"""The coverage page over a real repository (the study job is driven in test_web_browser.py)."""

from __future__ import annotations

import re

import pytest
from starlette.testclient import TestClient

from assistlearn.repository import Repository
from assistlearn.repository.review import coverage
from assistlearn.web import create_app
from web_support import build_repository, config, sign_in


@pytest.fixture
def db(tmp_path):
    return build_repository(tmp_path)


def test_the_coverage_page_counts_what_the_repository_has(db):
    with Repository(db) as repo:
        counts = coverage(repo, "tea-making")
    with TestClient(create_app(config(db))) as client:
        sign_in(client)
        page = client.get("/coverage").text
    table = page.split('id="coverage"')[1].split("</table>")[0]
    cells = [int(n) for n in re.findall(r"<td>(\d+)</td>", table)]
    assert sum(cells) == sum(counts.values()) and len(table.split("<tr>")) - 2 == len({k[:3] for k in counts})
