"""Caregiver wording for the simulated study: templates per behavior kind and speech label.

Templates are filled with the scenario step's ``action`` ("turn the kettle on")
and ``objects`` ("kettle"), so a new activity file gets sensible utterances
without code changes; besides those, the built-in templates name nothing of any
one activity (no tea, no kettle). Each template is written to carry one speech
label under the paper's rules (see :mod:`assistlearn.labeling.speech`):

* assertive: every sentence imperative ("Now turn the kettle on.");
* suggestive: propositional cue ("Maybe try turning the kettle on.");
* other: questions and statements without a cue ("Would you like the sugar?").

An activity file may word a behavior itself (``behaviors[].phrases``, by label):
those phrases then stand in for the kind's templates of that label
(:func:`phrase_bank`); tea-making's invitation, social talk, motivation and
questions about sugar and milk are its own this way.

Placeholders (:data:`~assistlearn.activities.wording.PLACEHOLDERS`): ``{action}``,
``{acting}`` (the action with its verb in -ing form), ``{object}`` (one of the
step's objects) and ``{name}`` (the person assisted). An action that itself
holds a suggestive cue word makes every utterance about it suggestive; the
tea-making actions hold none.
"""

from __future__ import annotations

import re
from typing import TYPE_CHECKING

import numpy as np

from ..activities.wording import fill_phrase, said_objects
from ..states import SpeechLabel

if TYPE_CHECKING:
    from collections.abc import Mapping

A, S, O = SpeechLabel.ASSERTIVE, SpeechLabel.SUGGESTIVE, SpeechLabel.OTHER

TEMPLATES: dict[str, dict[SpeechLabel, tuple[str, ...]]] = {
    "instruct": {
        A: ("{action}.", "Now {action}.", "Please {action}.", "Next, {action}.", "Okay, now {action}, please.",
            "Go ahead and {action}.", "{action} next.", "Now {action}. Look at the {object}."),
        S: ("Can you {action}?", "Could you {action} for me?", "Maybe you could {action} now.",
            "Why don't you {action}?", "If you want, you could {action} now.", "How about {acting} next?",
            "Maybe try {acting}.", "Let's {action}.", "Would you like to {action}?", "Perhaps {action} now?",
            "Do you want to {action} now?", "You could {action} next."),
        O: ("The next step is to {action}.", "Now we need to {action}.", "Do you remember what comes next?",
            "We are going to {action} now.", "Do you see the {object}?", "It is time to {action}.",
            "Are you ready to {action}?", "Okay, the {object} is right there."),
    },
    "invite": {
        A: ("Come and {action} with me.", "Come with me and {action}.", "Join me, {action} with me.",
            "Let me show you how to {action}.", "Come over here, it is time to {action}.",
            "Stand up and {action} with me."),
        S: ("Would you like to {action} with me?", "How about we {action}?", "Let's {action} together.",
            "Shall we {action}?", "Maybe we could {action} together?", "Do you want to {action}?",
            "Can you help me {action}?"),
        O: ("Hello {name}, how are you today? It is a good time to {action}.", "Are you in the mood to {action}?",
            "It is time to {action}.", "How do you feel about {acting}?",
            "Good morning, {name}. Are you ready to {action}?"),
    },
    "ask": {
        A: ("Tell me whether you want the {object}.", "Let me know about the {object}.",
            "Choose now, {object} or no {object}.", "Tell me, {object} or no {object}?"),
        S: ("Would you like to have the {object}?", "Maybe you would like the {object}?",
            "If you like, we can use the {object}.", "Do you want to try the {object}?",
            "Can you tell me if you want the {object}?", "How about the {object}?"),
        O: ("Would you like the {object}?", "Do you need the {object}?", "Do you want the {object}?",
            "Do you usually use the {object}?", "The {object}?", "And the {object}, yes or no?",
            "Is the {object} right for you?"),
    },
    "social": {
        A: ("Tell me about your day.", "Tell me about your family.", "Tell me how you are feeling today.",
            "Sit back and relax for a moment.", "Talk to me for a bit.", "Tell me about the {object}."),
        S: ("Can you tell me about your day?", "Maybe you could tell me about your family?",
            "Would you like to chat for a bit?", "Let's {action}.", "How about we chat for a bit?",
            "If you like, tell me about your day."),
        O: ("How are you doing today?", "How was your day?", "How is your family?",
            "What did you do this morning?", "Lovely weather today, isn't it?", "Did you sleep well last night?",
            "It is nice to see you today."),
    },
    "motivate": {
        A: ("Keep going, you are almost done.", "Don't give up now.", "Come on, {action}.",
            "Stay with me, we are almost finished.", "Think how nice it will be when we are done.",
            "Just {action} and we are almost done."),
        S: ("How about we finish together?", "Maybe just {action} and then you can rest?",
            "Would you like to try one more step?", "Let's do one more step together.",
            "Can you {action} for me? We are nearly there."),
        O: ("You are doing so well.", "We are almost done.", "It will be worth it, I promise.",
            "You have done most of it already.", "Only a few more steps to go.", "Are you sure you want to stop?"),
    },
    "reengage": {
        A: ("{name}, look over here.", "Look at the {object}.", "Come back and {action}.",
            "Focus on the {object}, please.", "Look at me, please.", "Turn around and look at the {object}."),
        S: ("Can we get back to it?", "Maybe we could {action} now?", "How about we {action}?",
            "Can you look at the {object} for me?", "Would you like to {action} now?"),
        O: ("Hey, are you still with me?", "Over here, {name}.", "What are you looking at?",
            "We were about to {action}.", "Are you with me?", "I am over here."),
    },
    "remind": {
        A: ("Remember to {action}.", "Don't forget to {action}.", "Now {action}, remember?",
            "Think about what comes next: {action}."),
        S: ("Maybe you forgot to {action}?", "Try to remember what comes next.",
            "Can you remember the next step? It is to {action}.", "Do you want to {action} now?"),
        O: ("You still need to {action}.", "Do you remember what comes next?", "The next step is to {action}.",
            "I think you forgot to {action}.", "We have not done this one yet."),
    },
    "correct": {
        A: ("Stop. {action}.", "Wait, that is not right. {action} instead.", "Don't do that. {action}.",
            "Put that back and {action}.", "Stop, {action} instead.", "Hold on, {action} first."),
        S: ("Maybe check that again?", "Can you {action} instead?", "Try to {action} instead.",
            "How about {acting} instead?", "Perhaps that is not quite right?"),
        O: ("Oops, that is not quite right.", "I think that goes somewhere else.", "That is not where it goes.",
            "We already did that step.", "Hmm, is that the right {object}?"),
    },
}  # fmt: skip
"""``TEMPLATES[kind][label]``: first utterances of a demonstration."""

FOLLOW_UPS: dict[SpeechLabel, tuple[str, ...]] = {
    A: ("Look at the {object}.", "Take your time.", "Use the {object}.", "Keep going.", "Now {action}.",
        "Good. {action}."),
    S: ("If you want, I can help.", "Maybe take your time.", "Try it slowly, there is no rush.", "Let's do it together."),
    O: ("You are doing great.", "Very good.", "The {object} is right over there.", "Good job, {name}.",
        "That's it."),
}  # fmt: skip
"""Second utterances, after a pause, by label."""

BEHAVIOR_KINDS: dict[str, str] = {
    "invite": "invite",
    "instruct_next_step": "instruct",
    "ask_sugar": "ask",
    "ask_milk": "ask",
    "social_conversation": "social",
    "motivate": "motivate",
    "reengage": "reengage",
    "remind": "remind",
    "correct": "correct",
}
"""Which template kind a behavior id uses; see :func:`phrase_kind` for other ids."""

_PREFIXES = ("Okay, ", "Alright, ", "Now, ", "So, ")


def phrase_kind(behavior: str) -> str:
    """The template kind of a behavior id: known ids, ``ask*`` -> ask, else instruct."""
    if behavior in BEHAVIOR_KINDS:
        return BEHAVIOR_KINDS[behavior]
    if behavior in TEMPLATES:
        return behavior
    return "ask" if behavior.startswith("ask") else "instruct"


def phrase_bank(
    kind: str,
    label: SpeechLabel,
    phrases: Mapping[SpeechLabel, tuple[str, ...]] | None = None,
    *,
    follow_up: bool = False,
) -> tuple[str, ...]:
    """The templates an utterance is drawn from: the behavior's own ``phrases`` of ``label``
    (``Behavior.phrases``, from the activity file) if it has them, else ``TEMPLATES[kind][label]``;
    ``FOLLOW_UPS[label]`` for a follow-up."""
    if follow_up:
        return FOLLOW_UPS[label]
    return (phrases or {}).get(label) or TEMPLATES[kind][label]


def _capitalize(text: str) -> str:
    # Upper-case the first letter of each sentence; "Ms. Potts" stays as written.
    return re.sub(r"(^|[.!?]\s+)([a-z])", lambda m: m.group(1) + m.group(2).upper(), text)


def compose_utterance(
    rng: np.random.Generator,
    kind: str,
    label: SpeechLabel,
    action: str,
    objects: tuple[str, ...] | list[str],
    *,
    phrases: Mapping[SpeechLabel, tuple[str, ...]] | None = None,
    name: str = "Ms. Potts",
    p_name: float = 0.0,
    p_prefix: float = 0.0,
    follow_up: bool = False,
) -> str:
    """One utterance of a behavior kind, worded to carry ``label``.

    Parameters
    ----------
    rng
        Source of the choices.
    kind
        A key of :data:`TEMPLATES` (see :func:`phrase_kind`).
    label
        The speech label the wording is to carry.
    action, objects
        The scenario step's action and objects; with no objects, the action's
        last word stands for the object.
    phrases
        The behavior's own wording by label (``Behavior.phrases``); see :func:`phrase_bank`.
    name
        How the demonstrator addresses the person.
    p_name, p_prefix
        Probabilities of opening with ``"{name}, "`` or a filler ("Okay, ").
    follow_up
        Use the short second-utterance phrases instead of the kind's templates.
    """
    bank = phrase_bank(kind, label, phrases, follow_up=follow_up)
    template = bank[rng.integers(len(bank))]
    objects = said_objects(action, objects)
    text = fill_phrase(template, action, objects[rng.integers(len(objects))], name)
    u = rng.random()
    if "{name}" not in template and u < p_name:
        text = f"{name}, {_lower_first(text, name)}"
    elif u < p_name + p_prefix and not text.startswith(("Now", "Okay", "Alright")):
        text = f"{_PREFIXES[rng.integers(len(_PREFIXES))]}{_lower_first(text, name)}"
    return _capitalize(text)


def _lower_first(text: str, name: str) -> str:
    # After a prefix the sentence goes on in lower case, but not "I" or a name.
    if text.startswith((name, "I ")):
        return text
    return text[0].lower() + text[1:]
