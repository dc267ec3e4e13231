"""How often the web app reads the records of the uploads waiting (web/pending.py), over a real app: each
once when the server starts (settling and finding orphans share the read), and on the Teach page only
those whose file changed since the last view, while a new, answered, edited or broken record shows at
the very next view, even one edited in place in the same tick of the file system's clock."""

from __future__ import annotations

import json
import os
import time

import pytest
from session_support import make_session
from starlette.testclient import TestClient

from assistlearn.web import create_app, pending
from web_support import build_repository, config, sign_in, upload_files


@pytest.fixture
def reads(monkeypatch):
    """The tokens of the records the app reads (``pending.read_record``), in order."""
    seen = []
    real = pending.read_record

    def spy(path, *args, **kwargs):
        seen.append(path.stem)
        return real(path, *args, **kwargs)

    monkeypatch.setattr(pending, "read_record", spy)
    return seen


def _upload(client, csrf, session) -> str:
    """Upload ``session`` on the Teach page; its token."""
    response = client.post("/teach", data={"csrf": csrf}, files=upload_files(session), follow_redirects=False)
    assert response.status_code == 303, response.text
    return response.headers["location"].rsplit("/", 1)[1]


def _view(client, reads) -> tuple[str, list[str]]:
    """The Teach page, and the records read to show it."""
    reads.clear()
    return client.get("/teach").text, sorted(reads)


def _edit_in_place(record, old: str, new: str) -> None:
    """Rewrite ``record`` in place (same inode), ``old`` made ``new`` (as long), its mtime put back."""
    info = record.stat()
    text = record.read_text()
    assert len(old) == len(new) and text.count(old) == 1
    with record.open("r+") as out:
        out.write(text.replace(old, new))
    os.utime(record, ns=(info.st_atime_ns, info.st_mtime_ns))
    assert record.stat().st_size == info.st_size and record.stat().st_mtime_ns == info.st_mtime_ns


def test_a_restart_reads_each_waiting_record_once(tmp_path, reads):
    db = build_repository(tmp_path / "site")
    with TestClient(create_app(config(db))) as client:
        csrf = sign_in(client)
        tokens = sorted(_upload(client, csrf, make_session(tmp_path / f"s{i}", id_=f"kettle-{i}")) for i in range(2))
    (tmp_path / "site" / "recordings" / "web-00000000000f").mkdir()  # an orphan, still found
    reads.clear()
    app = create_app(config(db))
    assert sorted(reads) == tokens
    assert app.state.site.uploads.orphans == ["web-00000000000f"]


def test_the_teach_page_reads_only_the_records_that_changed(tmp_path, reads, monkeypatch):
    monkeypatch.setattr(pending, "SETTLED_NS", 0, raising=False)  # as if every record were written long ago
    db = build_repository(tmp_path / "site")
    with TestClient(create_app(config(db))) as client:
        csrf = sign_in(client)
        first = _upload(client, csrf, make_session(tmp_path / "s1", id_="kettle-1"))
        assert _view(client, reads)[1] == [first]
        assert _view(client, reads)[1] == []  # unchanged: not read again
        second = _upload(client, csrf, make_session(tmp_path / "s2", id_="kettle-2"))
        page, read = _view(client, reads)
        assert read == [second] and f'href="/teach/{first}"' in page and f'href="/teach/{second}"' in page
        record = client.app.state.site.uploads.folder / f"{first}.json"
        time.sleep(0.05)  # past the clock's tick of the read: SETTLED_NS is 0 here
        _edit_in_place(record, '"account": "cara"', '"account": "dora"')
        page, read = _view(client, reads)
        assert read == [first] and "uploaded by dora" in page
        assert client.post(f"/teach/{second}/accept", data={"csrf": csrf}, follow_redirects=False).status_code == 303
        page, read = _view(client, reads)
        assert read == [] and f'href="/teach/{second}"' not in page and f'href="/teach/{first}"' in page
        data = json.loads(record.read_text())
        data["folder"] = "../elsewhere"
        (record.parent / "new.tmp").write_text(json.dumps(data))
        os.replace(record.parent / "new.tmp", record)  # replaced atomically: a new inode
        page, read = _view(client, reads)
        assert read == [first] and 'id="unreadable"' in page and f'href="/teach/{first}"' not in page


def test_a_record_edited_in_place_right_after_a_view_shows_at_the_next(tmp_path, reads):
    db = build_repository(tmp_path / "site")
    with TestClient(create_app(config(db))) as client:
        csrf = sign_in(client)
        token = _upload(client, csrf, make_session(tmp_path / "s1", id_="kettle-1"))
        record = client.app.state.site.uploads.folder / f"{token}.json"
        assert "uploaded by cara" in _view(client, reads)[0]
        _edit_in_place(record, '"account": "cara"', '"account": "dora"')  # maybe within the same tick
        page, read = _view(client, reads)
        assert read == [token] and "uploaded by dora" in page
        _edit_in_place(record, '"token": ', '"tokem": ')
        page, read = _view(client, reads)
        assert read == [token] and 'id="unreadable"' in page and f'href="/teach/{token}"' not in page
