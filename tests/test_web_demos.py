"""The demonstrations pages over a real repository: filter, page, speech, replay, corrections, unusable marks."""

from __future__ import annotations

import re

import pytest
from starlette.testclient import TestClient

from assistlearn.activities import load_activity
from assistlearn.agents.candidates import available_actions
from assistlearn.lfd import state_features
from assistlearn.repository import Repository
from assistlearn.repository.site import audit_log
from assistlearn.robot.display import choose_demonstration
from assistlearn.web import create_app
from web_support import ADMIN, build_repository, config, sign_in


@pytest.fixture
def db(tmp_path):
    return build_repository(tmp_path)


@pytest.fixture
def client(db):
    with TestClient(create_app(config(db))) as c:
        yield c


def _ids(html: str) -> list[str]:
    return re.findall(r'<td><a href="/demos/([^"]+)">', html)


def test_the_list_filters_and_pages_like_the_repository(client, db):
    sign_in(client)
    with Repository(db) as repo:
        total = repo.count()
        behavior = repo.behaviors()[0]
        wanted = [d.id for d in repo.demonstrations(behavior=behavior, speech="assertive")]
        unusable = [d.id for d in repo.demonstrations(usable=False)]
    first = client.get("/demos").text
    assert f"{total} demonstrations" in first and len(_ids(first)) == 50
    second = client.get("/demos?page=2").text
    assert _ids(second) and not set(_ids(second)) & set(_ids(first))
    assert _ids(client.get(f"/demos?behavior={behavior}&speech=assertive").text) == wanted
    assert _ids(client.get("/demos?usable=no").text) == unusable
    # htmx asks for the rows only.
    rows = client.get(f"/demos?behavior={behavior}", headers={"HX-Request": "true"}).text
    assert "<html" not in rows and "<table" in rows


def test_a_demonstration_page_plays_its_speech_and_replay(client, db):
    sign_in(client)
    with Repository(db) as repo:
        demo = next(d for d in repo.demonstrations(usable=True) if d.utterances and "<" not in d.text)
    page = client.get(f"/demos/{demo.id}").text
    assert demo.utterances[0].text.split()[0] in page and "Synthesized speech" in page
    wav = client.get(f"/demos/{demo.id}/speech.wav")
    assert wav.status_code == 200 and wav.content[:4] == b"RIFF" and len(wav.content) > 1000
    gif = client.get(f"/demos/{demo.id}/replay.gif")
    assert gif.status_code == 200 and gif.content[:6] == b"GIF89a"
    assert client.get("/demos/no-such-demo").status_code == 400


def test_a_label_correction_keeps_the_original_and_the_next_training_uses_it(client, db):
    sign_in(client)
    tea = load_activity("tea-making")
    with Repository(db) as repo:
        demo = next(d for d in repo.demonstrations(usable=True, labeled=True) if d.speech_label.value != "other")
        before = repo.labeled_behaviors()
    old = (demo.behavior, demo.speech_label, demo.movement_label)
    new_speech = "other"
    form = client.get(f"/demos/{demo.id}").text
    csrf = re.search(r'name="csrf" value="([^"]+)"', form).group(1)
    response = client.post(f"/demos/{demo.id}/labels", data={"speech": new_speech, "movement": demo.movement_label.value,
                                                             "csrf": csrf}, follow_redirects=False)
    assert response.status_code == 303
    page = client.get(f"/demos/{demo.id}").text
    assert f"from {old[1].value}/{old[2].value} to other/{old[2].value}" in page and "cara corrected" in page
    with Repository(db) as repo:
        after = repo.labeled_behaviors()
        new = (demo.behavior, repo.get(demo.id).speech_label, demo.movement_label)
        # What a new policy may choose from, and what the robot shows, are trained on the corrected labels.
        assert after[new] == before.get(new, 0) + 1 and after.get(old, 0) == before[old] - 1
        spec = available_actions(tea, after)
        assert spec[tea.encode_action(tea.behavior_ids.index(demo.behavior), *new[1:])]
        shown = choose_demonstration(repo, *new, step=demo.step, activity=tea.name)
        assert shown.words.speech_label.value == new_speech
        entry = next(e for e in audit_log(repo) if e.action == "labels.correct")
        assert (entry.who, entry.target, entry.detail["speech_before"]) == ("cara", demo.id, old[1].value)


def test_marking_unusable_takes_it_out_of_the_next_cart_training(client, db):
    sign_in(client, ADMIN)
    tea = load_activity("tea-making")
    with Repository(db) as repo:
        demo = repo.demonstrations(usable=True)[0]
        X_before, _ = state_features(tea, repo.demonstrations(usable=True))
    csrf = re.search(r'name="csrf" value="([^"]+)"', client.get(f"/demos/{demo.id}").text).group(1)
    assert client.post(f"/demos/{demo.id}/unusable", data={"reason": "", "csrf": csrf}).status_code == 400
    client.post(f"/demos/{demo.id}/unusable", data={"reason": "the left arm was lost", "csrf": csrf})
    assert "Unusable: the left arm was lost" in client.get(f"/demos/{demo.id}").text
    with Repository(db) as repo:
        X_after, _ = state_features(tea, repo.demonstrations(usable=True))
        assert len(X_after) == len(X_before) - 1 and not repo.get(demo.id).usable
        assert [e.action for e in audit_log(repo)][:1] == ["demonstration.unusable"]
    # An admin deletes it, with its words and frames.
    client.post(f"/demos/{demo.id}/delete", data={"csrf": csrf})
    assert client.get(f"/demos/{demo.id}").status_code == 400


def test_a_recording_outside_the_apps_folder_is_never_served(tmp_path):
    # An imported demonstration may name any .wav on the server as its recording.
    secret = tmp_path / "elsewhere.wav"
    secret.write_bytes(b"RIFF" + b"not for the browser" * 100)
    db = build_repository(tmp_path / "work", n_demonstrators=1, audio=secret)
    with Repository(db) as repo:
        demo = next(d for d in repo.demonstrations() if d.utterances and d.utterances[0].audio == str(secret))
    with TestClient(create_app(config(db))) as client:
        sign_in(client)
        wav = client.get(f"/demos/{demo.id}/speech.wav")
    assert wav.status_code == 200 and b"not for the browser" not in wav.content  # synthesized instead
