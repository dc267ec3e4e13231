"""Opening the repository: files that are not repositories, other schema versions, missing databases.

Most on SQLite files alone, where "untouched" means byte for byte; those that hold on any
back end use ``new_db`` (conftest.py), as the tests of ``test_repository.py`` do.
"""

from __future__ import annotations

import sqlite3
from pathlib import Path

import numpy as np
import pytest
from sqlalchemy import create_engine, inspect

from assistlearn.errors import RepositoryError
from assistlearn.repository import Repository
from repository_support import sql


# -- opening ----------------------------------------------------------------------------


@pytest.mark.parametrize("content", [
    bytes(np.random.default_rng(1).integers(0, 256, 4096, dtype=np.uint8)),
    b"id,behavior\n1,motivate\n",
    b"SQLite format 3\x00" + b"\xff" * 200,  # the header, then garbage
])
def test_a_file_that_is_not_a_database_is_refused_untouched(tmp_path, content):
    path = tmp_path / "junk.db"
    path.write_bytes(content)
    with pytest.raises(RepositoryError, match="corrupt database") as info:
        Repository(path)
    assert str(path) in str(info.value)
    assert path.read_bytes() == content
    assert sorted(p.name for p in tmp_path.iterdir()) == ["junk.db"]


def _foreign_database(path: Path) -> bytes:
    conn = sqlite3.connect(path)
    conn.execute("CREATE TABLE patients (name TEXT)")
    conn.execute("INSERT INTO patients VALUES ('someone')")
    conn.commit()
    conn.close()
    return path.read_bytes()


def test_another_applications_database_is_refused_untouched(tmp_path):
    path = tmp_path / "other.db"
    content = _foreign_database(path)
    for target in (path, f"sqlite:///{path}"):
        with pytest.raises(RepositoryError, match="not an assistlearn repository") as info:
            Repository(target)
        assert str(path) in str(info.value)
    assert path.read_bytes() == content


def test_another_applications_database_on_any_back_end_is_refused_untouched(new_db):
    url = new_db()
    sql(url, "CREATE TABLE patients (name TEXT)")
    with pytest.raises(RepositoryError, match="not an assistlearn repository .*patients"):
        Repository(url)
    engine = create_engine(url)
    assert inspect(engine).get_table_names() == ["patients"]
    engine.dispose()


def test_another_schema_version_is_refused_untouched(new_db):
    url = new_db()
    Repository(url).close()
    sql(url, "UPDATE assistlearn_meta SET value = '99' WHERE key = 'schema_version'")
    with pytest.raises(RepositoryError, match="schema version 99"):
        Repository(url)
    assert sql(url, "SELECT value FROM assistlearn_meta WHERE key = 'schema_version'") == [("99",)]


def test_missing_and_empty_databases(tmp_path):
    with pytest.raises(RepositoryError, match="no such repository"):
        Repository(tmp_path / "absent.db", create=False)
    assert not (tmp_path / "absent.db").exists()
    with pytest.raises(RepositoryError, match="does not exist"):
        Repository(tmp_path / "no" / "folder.db")
    with pytest.raises(RepositoryError, match="folder"):
        Repository(tmp_path)
    empty = tmp_path / "empty.db"
    empty.touch()
    with pytest.raises(RepositoryError, match="empty database"):
        Repository(empty, create=False)
    with Repository(empty) as repo:  # an empty file is an empty database: it becomes a repository
        assert repo.count() == 0


def test_bad_urls_and_missing_drivers_are_repository_errors():
    with pytest.raises(RepositoryError):
        Repository("nosuchdialect://host/db")


def test_closed_repository_refuses_work():
    with Repository(":memory:") as repo:
        pass
    with pytest.raises(RepositoryError, match="closed"):
        repo.count()
