"""Tests of assistlearn.users.population: each kind of user against its stated distribution.

The distributions are those of the module docstring (and docs/users.md). Each test
draws a few hundred users, loads them back through ``load_profile`` and reads
their preferences through ``Profile.preferred_for``, so what is checked is what a
model built from the files does, not the generator's own bookkeeping.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from assistlearn.activities import load_activity
from assistlearn.errors import ProfileError
from assistlearn.states import FunctioningState, label_index
from assistlearn.users import (
    KINDS,
    UserModel,
    build_phases,
    bundled_population,
    bundled_profiles,
    generate_profiles,
    load_profile,
    resolve_users,
    write_population,
)
from assistlearn.users.population import BUNDLED_SEED, BUNDLED_USERS_PER_KIND
from cli_support import assert_ok, assert_user_error, run

FNC = list(FunctioningState)
N = 300


@pytest.fixture(scope="module")
def drawn(tea, tmp_path_factory):
    """``drawn(kind)``: (the mappings, the loaded profiles) of N users of ``kind``, seed 7."""
    cache = {}

    def draw(kind: str):
        if kind not in cache:
            folder = tmp_path_factory.mktemp(kind)
            paths = write_population(folder, tea, kind, N, seed=7)
            cache[kind] = generate_profiles(tea, kind, N, seed=7), [load_profile(p) for p in paths]
        return cache[kind]

    return draw


def pairs(tea, profile) -> np.ndarray:
    """``pair[k, f]``: the index of the preferred (speech, movement) pair in each (step, functioning)."""
    return np.array([[label_index(*profile.preferred_for(s, f)) for f in FNC] for s in tea.step_ids])


def runs(values) -> int:
    """Number of runs of equal neighbours: ``[a, a, b, a] -> 3``."""
    return 1 + sum(a != b for a, b in zip(values, values[1:]))


# -- every kind --------------------------------------------------------------------------


@pytest.mark.parametrize("kind", KINDS)
def test_every_user_has_the_common_parameters_from_their_distributions(drawn, kind):
    _, profiles = drawn(kind)
    assert [p.name for p in profiles] == [f"{kind}-{i:03d}" for i in range(1, N + 1)]
    assert {p.kind for p in profiles} == {kind} and {p.compliance for p in profiles} == {1.0}
    noise = np.array([p.noise for p in profiles])
    persistence = np.array([p.persistence for p in profiles])
    lapse = np.array([[p.lapse[f] for f in FunctioningState.names()[1:]] for p in profiles])
    assert noise.min() >= 0.05 and noise.max() <= 0.3
    assert persistence.min() >= 0.3 and persistence.max() <= 0.7
    assert all(math.fsum(row) == pytest.approx(1.0, abs=1e-12) for row in lapse) and lapse.min() >= 0
    # Uniform and Dirichlet(2, 2, 2, 2) means: 0.175, 0.5 and a quarter each (generous: 5 standard errors).
    assert noise.mean() == pytest.approx(0.175, abs=5 * 0.072 / math.sqrt(N))
    assert persistence.mean() == pytest.approx(0.5, abs=5 * 0.115 / math.sqrt(N))
    np.testing.assert_allclose(lapse.mean(axis=0), 0.25, atol=5 * 0.194 / math.sqrt(N))
    assert len({p.seed for p in profiles}) == N  # each user its own noise


@pytest.mark.parametrize("kind", KINDS)
def test_the_bundled_population_loads_and_builds(tea, kind):
    files = sorted(bundled_population().glob(f"{kind}-*.yaml"))
    assert [f.stem for f in files] == [f"{kind}-{i:02d}" for i in range(1, BUNDLED_USERS_PER_KIND + 1)]
    for f in files:
        profile = load_profile(f)
        assert (profile.name, profile.kind) == (f.stem, kind)
        phases = build_phases(tea, profile)
        base = UserModel.build(tea, profile)
        assert np.array_equal(phases[0].model.T_fnc, base.T_fnc)
        assert len(phases) == 1 + len(profile.drift)


# -- the kinds, one by one ------------------------------------------------------------------


def test_global_users_prefer_one_pair_uniform_over_the_nine(tea, drawn):
    _, profiles = drawn("global")
    chosen = []
    for p in profiles:
        table = pairs(tea, p)
        assert (table == table[0, 0]).all() and not p.overrides and not p.drift
        assert p.partial_success == {"speech_only": 0.0, "movement_only": 0.0}
        chosen.append(table[0, 0])
    counts = np.bincount(chosen, minlength=9)
    assert stats.chisquare(counts).pvalue > 1e-4, counts


def test_by_functioning_users_split_the_functioning_states_into_two_or_three_groups(tea, drawn):
    _, profiles = drawn("by-functioning")
    sizes = []
    for p in profiles:
        table = pairs(tea, p)
        assert (table == table[0]).all()  # the same in every step
        groups = len(set(table[0].tolist()))  # distinct pairs: one group, one pair
        sizes.append(groups)
        assert len(p.overrides) == groups - 1
        assert all(o.functioning and not o.steps for o in p.overrides)
        assert label_index(p.preferred_speech, p.preferred_movement) == table[0, FNC.index(FunctioningState.FOCUSED)]
        assert FunctioningState.FOCUSED not in {f for o in p.overrides for f in o.functioning}
    # Two or three groups with probability 1/2 each.
    assert 0.35 < np.mean(np.array(sizes) == 2) < 0.65


def test_by_step_users_change_preference_at_two_to_four_contiguous_segments(tea, drawn):
    data, profiles = drawn("by-step")
    counts = []
    for d, p in zip(data, profiles):
        table = pairs(tea, p)
        assert (table == table[:, :1]).all()  # the same in every functioning state
        # The first segment is the base, each next one an override: contiguous, in order.
        later = [s for o in d["overrides"] for s in o["when"]["step"]]
        first = list(tea.step_ids[: tea.n_steps - len(later)])
        assert first and first + later == list(tea.step_ids)
        assert all(o["when"]["step"] for o in d["overrides"])
        # Adjacent segments differ: each segment is one run of equal pairs along the steps.
        assert runs(table[:, 0].tolist()) == 1 + len(d["overrides"])
        counts.append(1 + len(d["overrides"]))
    assert set(counts) == {2, 3, 4}


def test_graded_users_have_partial_success_in_its_range(tea, drawn):
    _, profiles = drawn("graded")
    partial = np.array([[p.partial_success["speech_only"], p.partial_success["movement_only"]] for p in profiles])
    assert partial.min() >= 0.2 and partial.max() <= 0.7
    np.testing.assert_allclose(partial.mean(axis=0), 0.45, atol=5 * 0.144 / math.sqrt(N))
    assert all((pairs(tea, p) == pairs(tea, p)[0, 0]).all() for p in profiles)


def test_drifting_users_change_their_preferred_pair_once_or_twice(tea, drawn):
    _, profiles = drawn("drifting")
    n_entries, with_groups = [], 0
    for p in profiles:
        episodes = [d.from_episode for d in p.drift]
        n_entries.append(len(episodes))
        assert 30 <= episodes[0] <= 70
        if len(episodes) == 2:
            assert 30 <= episodes[1] - episodes[0] <= 70
        phases = p.phases()
        assert [e for e, _ in phases] == [0, *episodes]
        base = [label_index(q.preferred_speech, q.preferred_movement) for _, q in phases]
        assert all(a != b for a, b in zip(base, base[1:]))
        with_groups += bool(p.overrides)
        for _, q in phases:  # the same structure in every phase: global, or the same groups
            assert [o.functioning for o in q.overrides] == [o.functioning for o in p.overrides]
    assert set(n_entries) == {1, 2}
    assert 0.35 < with_groups / N < 0.65


def test_mixed_users_combine_several_structures(tea, drawn):
    _, profiles = drawn("mixed")
    graded = drifting = 0
    for p in profiles:
        table = pairs(tea, p)
        assert all(o.steps and o.functioning for o in p.overrides)
        assert runs(table[:, 0].tolist()) >= 2  # the focused user's pair changes along the activity
        assert all(len(set(row.tolist())) >= 2 for row in table)  # and differs by functioning in every step
        graded += p.partial_success["speech_only"] > 0
        drifting += bool(p.drift)
    assert 0.35 < graded / N < 0.65
    assert 0.2 < drifting / N < 0.47


# -- same seed, same files ---------------------------------------------------------------------


def test_same_seed_same_bytes_and_user_i_does_not_depend_on_n(tea, tmp_path):
    a = write_population(tmp_path / "a", tea, "mixed", 12, seed=3)
    b = write_population(tmp_path / "b", tea, "mixed", 12, seed=3)
    assert [p.read_bytes() for p in a] == [p.read_bytes() for p in b]
    c = write_population(tmp_path / "c", tea, "mixed", 12, seed=4)
    assert [p.read_bytes() for p in a] != [p.read_bytes() for p in c]
    assert generate_profiles(tea, "mixed", 3, 3) == generate_profiles(tea, "mixed", 12, 3)[:3]
    # Two kinds with the same seed are independent draws.
    assert generate_profiles(tea, "global", 1, 3)[0]["seed"] != generate_profiles(tea, "graded", 1, 3)[0]["seed"]


def test_the_bundled_population_is_what_the_command_generates(tmp_path):
    out = tmp_path / "population"
    for kind in KINDS:
        assert_ok(run("users", "generate", "--kind", kind, "--n", BUNDLED_USERS_PER_KIND, "--seed", BUNDLED_SEED,
                      "--activity", "tea-making", "--out", out))
    bundled = {p.name: p.read_bytes() for p in bundled_population().iterdir() if p.is_file()}
    assert bundled == {p.name: p.read_bytes() for p in out.iterdir()}
    assert len(bundled) == len(KINDS) * BUNDLED_USERS_PER_KIND


@pytest.mark.parametrize("kind, n, seed, error", [("nope", 3, 0, "nope"), ("global", 0, 0, "n must"), ("global", 2, -1, "seed")])
def test_bad_arguments(tea, kind, n, seed, error):
    with pytest.raises(ValueError, match=error):
        generate_profiles(tea, kind, n, seed)


# -- the command ---------------------------------------------------------------------------------


def test_users_generate_writes_n_files_the_same_for_the_same_seed(tmp_path):
    result = run("users", "generate", "--kind", "by-step", "--n", 4, "--seed", 5, "--out", tmp_path / "a")
    assert_ok(result)
    assert "4 users of kind by-step" in result.stdout
    files = sorted((tmp_path / "a").iterdir())
    assert [f.name for f in files] == [f"by-step-0{i}.yaml" for i in range(1, 5)]
    assert_ok(run("users", "generate", "--kind", "by-step", "--n", 4, "--seed", 5, "--out", tmp_path / "b"))
    assert [f.read_bytes() for f in files] == [f.read_bytes() for f in sorted((tmp_path / "b").iterdir())]


def test_users_generate_again_keeps_a_profile_edited_by_hand(tmp_path):
    command = ("users", "generate", "--kind", "global", "--n", 3, "--seed", 5, "--out", tmp_path)
    assert_ok(run(*command))
    before = {f.name: f.read_bytes() for f in tmp_path.iterdir()}
    assert_ok(run(*command))  # the same command again: the same files, nothing refused
    assert {f.name: f.read_bytes() for f in tmp_path.iterdir()} == before
    edited = tmp_path / "global-02.yaml"
    edited.write_text(edited.read_text(encoding="utf-8").replace("compliance: 1.0", "compliance: 0.8"), encoding="utf-8")
    (tmp_path / "global-01.yaml").unlink()
    assert_user_error(run(*command), edited, "--out")
    assert "compliance: 0.8" in edited.read_text(encoding="utf-8")  # kept
    assert not (tmp_path / "global-01.yaml").exists()  # refused before anything was written


def test_a_profile_drawn_for_an_activity_file_names_the_file_not_its_folders(tmp_path):
    from assistlearn.activities import activity_path

    activity = tmp_path / "private" / "mine.yaml"
    activity.parent.mkdir()
    activity.write_text(activity_path("tea-making").read_text(encoding="utf-8").replace("name: tea-making",
                                                                                       "name: my tea"), encoding="utf-8")
    assert_ok(run("users", "generate", "--kind", "global", "--n", 1, "--out", tmp_path / "u", "--activity", activity))
    text = (tmp_path / "u" / "global-01.yaml").read_text(encoding="utf-8")
    assert "--activity mine.yaml" in text and "private" not in text


@pytest.mark.parametrize("kind", ["by-step", "mixed"])
def test_users_who_differ_along_the_steps_of_a_one_step_activity_name_its_file(tmp_path, kind):
    one = tmp_path / "one.yaml"
    one.write_text("name: one\nbehaviors: [{id: invite, name: Invite}]\n"
                   "steps: [{id: start, behavior: invite, action: start, objects: []}]\n"
                   "assistance: [{when: {}, behavior: step}]\n"
                   "start: {step: start, functioning: focused, activity: idle}\n", encoding="utf-8")
    line = assert_user_error(run("users", "generate", "--kind", kind, "--out", tmp_path / "u", "--activity", one),
                             f"{one}: field 'steps'", kind)
    assert "one step" in line and not (tmp_path / "u").exists()


def test_users_generate_help_and_an_unknown_kind(tmp_path):
    result = run("users", "generate", "--help")
    assert_ok(result)
    assert "--kind" in result.stdout and "--seed" in result.stdout
    assert_user_error(run("users", "generate", "--kind", "sleepy", "--out", tmp_path / "x"), "sleepy", "by-step")
    assert not (tmp_path / "x").exists()


# -- resolve_users ---------------------------------------------------------------------------------


def test_resolve_users_takes_names_files_and_folders(tmp_path):
    write_population(tmp_path / "pop", load_activity("tea-making"), "global", 2, 0)
    one = tmp_path / "pop" / "global-01.yaml"
    got = resolve_users(f"user1, {one},{tmp_path / 'pop'},user6")
    assert got == ["user1", one, tmp_path / "pop" / "global-01.yaml", tmp_path / "pop" / "global-02.yaml", "user6"]
    assert resolve_users(str(bundled_population()))[:1] == [bundled_population() / "by-functioning-01.yaml"]
    assert resolve_users(",".join(bundled_profiles())) == bundled_profiles()


@pytest.mark.parametrize("spec, fragment", [("user1,user9", "user9"), ("user1,,user2", "empty"), ("{empty}", "no user profiles")])
def test_resolve_users_names_a_bad_item(tmp_path, spec, fragment):
    (tmp_path / "empty").mkdir()
    with pytest.raises(ProfileError, match=fragment) as info:
        resolve_users(spec.format(empty=tmp_path / "empty"))
    assert "\n" not in str(info.value)
