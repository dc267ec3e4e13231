"""A change to any compiled module drops the cached machine code of all of them."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numba
import pytest

from assistlearn import _numba_cache


@pytest.mark.parametrize("user_dir", [False, True], ids=["beside the sources", "NUMBA_CACHE_DIR"])
def test_a_changed_source_drops_every_compiled_modules_cache(tmp_path, monkeypatch, user_dir):
    # On a copy of the compiled modules: the real cache stays for the processes the suite starts
    # (dropping it made each recompile the trainer, about 50 s). With NUMBA_CACHE_DIR set, Numba
    # caches there (a folder per source folder), and a stale copy there was kept before.
    src = tmp_path / "src"
    for name in _numba_cache.COMPILED:
        (src / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(_numba_cache._ROOT / name, src / name)
    monkeypatch.setattr(_numba_cache, "_ROOT", src)
    root = str(tmp_path / "numba-cache") if user_dir else ""
    monkeypatch.setattr(numba.config, "CACHE_DIR", root)
    where = lambda name: _numba_cache._cache_dir(src / name, root or None)  # noqa: E731
    stamp = where("agents/_kernel.py") / "numba-sources.sha256"
    dummies = [where(name) / f"{Path(name).stem}.dummy-0.py311.nbi" for name in _numba_cache.COMPILED]
    for dummy in dummies:
        dummy.parent.mkdir(parents=True, exist_ok=True)
        dummy.write_bytes(b"stale")
    _numba_cache.drop_stale()  # no stamp yet: a first run after an install
    assert not any(d.exists() for d in dummies)
    current = stamp.read_text()
    for dummy in dummies:
        dummy.write_bytes(b"fresh")
    _numba_cache.drop_stale()  # unchanged sources: the cache stays
    assert all(d.exists() for d in dummies) and stamp.read_text() == current
    with open(src / "agents" / "ucb.py", "a", encoding="utf-8") as source:
        source.write("# an edit\n")
    _numba_cache.drop_stale()  # one source changed: every module's cache goes
    assert not any(d.exists() for d in dummies) and stamp.read_text() != current


def test_numba_cache_dir_is_where_numba_caches(tmp_path):
    # The folder _cache_dir names is the one Numba writes to (in a fresh process with the variable set).
    script = (
        "from numba import njit\n"
        "@njit(cache=True)\n"
        "def f(x):\n"
        "    return x + 1\n"
        "f(1)\n"
    )
    module = tmp_path / "mod" / "cached_mod.py"
    module.parent.mkdir()
    module.write_text(script, encoding="utf-8")
    cache = tmp_path / "numba-cache"
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    subprocess.run([sys.executable, str(module)], env=env, check=True, timeout=300, capture_output=True)
    assert list(_numba_cache._cache_dir(module, str(cache)).glob("cached_mod.*.nbi"))


def test_every_module_with_cached_compiled_code_is_watched():
    # A module whose cached code others inline, left out, would keep a stale copy in them.
    cached = {str(path.relative_to(_numba_cache._ROOT)) for path in _numba_cache._ROOT.rglob("*.py")
              if "cache=True" in path.read_text(encoding="utf-8") and path.name != "_numba_cache.py"}
    assert cached == set(_numba_cache.COMPILED)


def test_both_learners_share_one_compiled_trainer():
    # Each distinct set of argument types is compiled anew (tens of seconds on two cores): the
    # warm-up's Q-learning and pooled runs must meet one compiled kernel (in a fresh process,
    # where no other test has compiled another).
    script = (
        "from assistlearn.activities import load_activity\n"
        "from assistlearn.agents import _kernel\n"
        "from assistlearn.experiments.warmup import compile_learners\n"
        "compile_learners(load_activity('tea-making'))\n"
        "print(len(_kernel.run_kernel.signatures), len(_kernel.greedy_policies.signatures))\n"
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=600, check=True)
    assert done.stdout.split() == ["1", "1"], done.stdout + done.stderr
