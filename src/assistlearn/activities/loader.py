"""Load an activity from a YAML file or a bundled name."""

from __future__ import annotations

from pathlib import Path

from .._files import bundled_names, load_yaml, resolve_data_file
from ..errors import ActivityError
from ..states import ActivityState, FunctioningState, SpeechLabel
from .model import ANY, STEP_BEHAVIOR, Activity, Behavior, DemonstratedBehavior, Rule, Scenario, Step, never_applies
from .schema import ACTIVITY_SCHEMA
from .wording import phrase_placeholders


def bundled_activities() -> list[str]:
    """Names of the activities shipped with assistlearn."""
    return bundled_names(__package__, "data")


def activity_path(name_or_path: str | Path) -> Path:
    """Resolve a bundled activity name or a file path to a path."""
    return resolve_data_file(name_or_path, __package__, "data", "activity", ActivityError)


def _as_tuple(value: str | list[str]) -> tuple[str, ...]:
    return (value,) if isinstance(value, str) else tuple(value)


def load_activity(name_or_path: str | Path = "tea-making") -> Activity:
    """Load and check an activity.

    Parameters
    ----------
    name_or_path
        A bundled activity name (see :func:`bundled_activities`) or a YAML file.

    Raises
    ------
    ActivityError
        If the file is missing, malformed, or names unknown steps, behaviors or states.
    """
    path = activity_path(name_or_path)
    data = load_yaml(path, ACTIVITY_SCHEMA, error=ActivityError)

    def fail(message: str, field: str) -> ActivityError:
        return ActivityError(message, file=path, field=field)

    behaviors = tuple(
        Behavior(b["id"], b["name"], b.get("description", ""), _phrases(b.get("phrases", {}), f"behaviors.{i}", fail))
        for i, b in enumerate(data["behaviors"])
    )
    behavior_ids = [b.id for b in behaviors]
    _no_duplicates(behavior_ids, "behaviors", fail)
    _not_reserved(behavior_ids, "behaviors", STEP_BEHAVIOR,
                  "in an assistance rule, behavior: step means each step's own behavior", fail)

    steps = []
    for i, s in enumerate(data["steps"]):
        if s["behavior"] not in behavior_ids:
            raise fail(f"unknown behavior {s['behavior']!r}", f"steps.{i}.behavior")
        steps.append(
            Step(s["id"], s["behavior"], s["action"], tuple(s.get("objects", ())), bool(s.get("optional", False)))
        )
    step_ids = [s.id for s in steps]
    _no_duplicates(step_ids, "steps", fail)
    _not_reserved(step_ids, "steps", ANY, "in an assistance rule or a scenario, step: any means every step", fail)
    if steps[-1].optional:
        raise fail("the last (terminal) step cannot be optional", f"steps.{len(steps) - 1}.optional")

    def names(values: str | list[str], vocabulary: list[str], where: str, allow_any: bool = True):
        values = _as_tuple(values)
        if allow_any and values == (ANY,):
            return ()
        for j, v in enumerate(values):
            if v not in vocabulary:
                raise fail(f"unknown name {v!r} (choose from {', '.join(vocabulary)})", f"{where}.{j}" if len(values) > 1 else where)
        return values

    rules = []
    for i, r in enumerate(data["assistance"]):
        when = r["when"]
        rule_steps = names(when.get("step", ANY), step_ids, f"assistance.{i}.when.step")
        fnc = names(when.get("functioning", ANY), list(FunctioningState.names()), f"assistance.{i}.when.functioning")
        if r["behavior"] != STEP_BEHAVIOR and r["behavior"] not in behavior_ids:
            raise fail(f"unknown behavior {r['behavior']!r}", f"assistance.{i}.behavior")
        rules.append(Rule(rule_steps, tuple(FunctioningState(f) for f in fnc), r["behavior"]))
    unused = never_applies(rules, step_ids)
    if unused is not None:  # the first rule that matches a state decides it
        raise fail("this rule never applies: every state it names is decided by a rule before it "
                   "(a rule for every state, when: {}, goes last)", f"assistance.{unused.index}.when")

    start = data["start"]
    if start["step"] not in step_ids:
        raise fail(f"unknown step {start['step']!r}", "start.step")

    demos = []
    numbers: set[int] = set()
    for i, d in enumerate(data.get("demonstrations", ())):
        where = f"demonstrations.{i}"
        number = int(d["number"])  # the schema's "integer" admits 2.0, which demonstration ids format with :02d
        if number in numbers:
            raise fail(f"duplicate number {number} (a demonstration names its entry by number)", f"{where}.number")
        numbers.add(number)
        if d["behavior"] not in behavior_ids:
            raise fail(f"unknown behavior {d['behavior']!r}", f"{where}.behavior")
        sc = d["scenario"]
        demos.append(
            DemonstratedBehavior(
                number,
                d["text"],
                d["behavior"],
                Scenario(
                    names(sc["step"], step_ids, f"{where}.scenario.step") or tuple(step_ids),
                    tuple(FunctioningState(f) for f in names(sc["functioning"], list(FunctioningState.names()), f"{where}.scenario.functioning", False)),
                    tuple(ActivityState(a) for a in names(sc["activity"], list(ActivityState.names()), f"{where}.scenario.activity", False)),
                ),
            )
        )

    activity = Activity(
        name=data["name"],
        description=data.get("description", "").strip(),
        behaviors=behaviors,
        steps=tuple(steps),
        rules=tuple(rules),
        start=(step_ids.index(start["step"]), FunctioningState(start["functioning"]), ActivityState(start["activity"])),
        demonstrations=tuple(demos),
        source=str(path),
    )
    uncovered = [
        f"{activity.step_ids[k]}/{f.value}"
        for k in range(activity.n_steps)
        for f in FunctioningState
        if activity.appropriate[k, f.index] < 0
    ]
    if uncovered:
        raise fail(f"no rule gives a behavior for {', '.join(uncovered[:4])}", "assistance")
    return activity


def _phrases(given: dict[str, list[str]], where: str, fail) -> dict[SpeechLabel, tuple[str, ...]]:
    # A misspelled placeholder would only fail, as a KeyError, once a demonstrator draws the phrase.
    for label, phrases in given.items():
        for j, phrase in enumerate(phrases):
            try:
                phrase_placeholders(phrase)
            except ValueError as e:
                raise fail(str(e), f"{where}.phrases.{label}.{j}") from None
    return {label: tuple(given[label.value]) for label in SpeechLabel if label.value in given}


def _not_reserved(ids: list[str], field: str, word: str, meaning: str, fail) -> None:
    # An id spelled like a keyword of the file would be read with the keyword's meaning.
    if word in ids:
        raise fail(f"the id {word!r} is reserved ({meaning})", f"{field}.{ids.index(word)}.id")


def _no_duplicates(ids: list[str], field: str, fail) -> None:
    seen: set[str] = set()
    for i, x in enumerate(ids):
        if x in seen:
            raise fail(f"duplicate id {x!r}", f"{field}.{i}.id")
        seen.add(x)
