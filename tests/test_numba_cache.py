"""A change to any compiled module drops the cached machine code of all of them."""

from __future__ import annotations

from assistlearn import _numba_cache


def test_a_changed_source_drops_every_compiled_modules_cache():
    cache = _numba_cache._ROOT / "agents" / "__pycache__"
    cache.mkdir(exist_ok=True)
    stamp = cache / "numba-sources.sha256"
    dummy = cache / "_kernel.dummy-0.py311.nbi"
    dummy.write_bytes(b"stale")
    stamp.write_text("an older version of the sources")
    _numba_cache.drop_stale()
    assert not dummy.exists()
    current = stamp.read_text()
    dummy.write_bytes(b"fresh")
    _numba_cache.drop_stale()  # unchanged sources: the cache stays
    assert dummy.exists() and stamp.read_text() == current
    dummy.unlink()


def test_every_module_with_cached_compiled_code_is_watched():
    # A module whose cached code others inline, left out, would keep a stale copy in them.
    cached = {str(path.relative_to(_numba_cache._ROOT)) for path in _numba_cache._ROOT.rglob("*.py")
              if "cache=True" in path.read_text(encoding="utf-8") and path.name != "_numba_cache.py"}
    assert cached == set(_numba_cache.COMPILED)
