"""A non-tea activity for the tests of the simulated caregivers' words (``test_study_words.py``) and of
hearing them (``test_ingest_recognition.py``): every phrase kind, with or without its own wording.

A plain module, not a test file.
"""

from __future__ import annotations

from pathlib import Path

from assistlearn.activities import Activity, load_activity

DRESSING = """\
name: dressing
behaviors:
  - {id: invite, name: Invite to get dressed}
  - {id: instruct, name: Instruct next step}
  - {id: ask_jumper, name: Ask if the user wants a jumper}
  - {id: social, name: Make social conversation}
  - {id: motivate, name: Motivate}
  - {id: reengage, name: Re-engage}
  - {id: remind, name: Remind}
  - {id: correct, name: Correct}
steps:
  - {id: start, behavior: invite, action: get dressed, objects: [clothes, wardrobe]}
  - {id: shirt, behavior: instruct, action: put on your shirt, objects: [shirt, buttons]}
  - {id: ask_jumper, behavior: ask_jumper, action: decide on a jumper, objects: [jumper]}
  - {id: jumper, behavior: instruct, action: pull the jumper over your head, objects: [jumper], optional: true}
  - {id: chat, behavior: social, action: chat about the garden, objects: [garden, roses]}
  - {id: shoes, behavior: instruct, action: put on your shoes, objects: [shoes, laces]}
assistance:
  - {when: {functioning: distracted}, behavior: reengage}
  - {when: {functioning: memory_lapse}, behavior: remind}
  - {when: {functioning: misjudgment}, behavior: correct}
  - {when: {functioning: apathetic}, behavior: motivate}
  - {when: {functioning: focused}, behavior: step}
start: {step: start, functioning: focused, activity: idle}
demonstrations:
  - {number: 1, text: Invite the senior to get dressed., behavior: invite,
     scenario: {step: start, functioning: focused, activity: idle}}
  - {number: 2, text: Instruct the next step., behavior: instruct,
     scenario: {step: [shirt, jumper, shoes], functioning: focused, activity: completed}}
  - {number: 3, text: Ask about a jumper., behavior: ask_jumper,
     scenario: {step: ask_jumper, functioning: focused, activity: completed}}
  - {number: 4, text: Chat about the garden., behavior: social,
     scenario: {step: chat, functioning: focused, activity: completed}}
  - {number: 5, text: Motivate., behavior: motivate, scenario: {step: any, functioning: apathetic, activity: declining}}
  - {number: 6, text: Re-engage., behavior: reengage, scenario: {step: any, functioning: distracted, activity: idle}}
  - {number: 7, text: Remind., behavior: remind, scenario: {step: any, functioning: memory_lapse, activity: idle}}
  - {number: 8, text: Correct., behavior: correct, scenario: {step: any, functioning: misjudgment, activity: incorrect}}
"""
"""An activity with a behavior of every phrase kind and no phrases of its own."""

ASK_JUMPER = "  - {id: ask_jumper, name: Ask if the user wants a jumper}\n"
"""The behavior entry that :func:`load_dressing` can replace."""

OWN_PHRASES = """\
  - id: ask_jumper
    name: Ask if the user wants a jumper
    phrases:
      assertive: ["Pick a {object} from the wardrobe, {name}."]
      suggestive: ["Maybe a warm {object} today?", "You might want a {object} in this weather."]
      other: ["Is it cold enough for a {object} today?", "The {object} is on the bed."]
"""
"""The question about the jumper in the dressing activity's own words."""


def load_dressing(folder: Path, ask_jumper: str = ASK_JUMPER) -> Activity:
    """The dressing activity written to ``folder`` and loaded, with ``ask_jumper`` as that behavior's entry
    (:data:`OWN_PHRASES`: in its own words)."""
    path = folder / "dressing.yaml"
    path.write_text(DRESSING.replace(ASK_JUMPER, ask_jumper), encoding="utf-8")
    return load_activity(path)
