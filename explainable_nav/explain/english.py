"""Plain-English grammar the sentences share: plurals, articles, lists and sentence case.

>>> join_words(["a", "b", "c"]), join_xplanning(["a", "b"]), plural("policy"), article("intrusiveness")
('a, b and c', 'a, and b', 'policies', 'an intrusiveness')
"""

from __future__ import annotations

from typing import Sequence

# Adverbs that are written "somewhat intrusive" in prose but "somewhat-intrusive" as a level name.
_ADVERBS = {"somewhat", "very", "slightly", "highly", "extremely", "moderately", "fairly", "quite", "rather"}


def plural(word: str) -> str:
    if word.endswith(("s", "x", "z", "ch", "sh")):
        return word + "es"
    if word.endswith("y") and word[-2:-1] not in tuple("aeiou"):
        return word[:-1] + "ies"
    return word + "s"


def article(phrase: str) -> str:
    """``phrase`` with "a" or "an" by its first letter (the original's rule, not by sound)."""
    return ("an " if phrase[:1].lower() in "aeiou" else "a ") + phrase


def level_prose(level: str) -> str:
    """A level name as prose: "somewhat-intrusive" -> "somewhat intrusive"; others unchanged."""
    head, sep, tail = level.partition("-")
    return f"{head} {tail}" if sep and head.lower() in _ADVERBS else level


def join_words(items: Sequence[str]) -> str:
    """Plain English: "a", "a and b", "a, b and c"; semicolons when an item has its own list."""
    items = list(items)
    if len(items) <= 1:
        return "".join(items)
    nested = any("," in i or " and " in i for i in items)
    if len(items) == 2:
        return f"{items[0]}{', and ' if nested else ' and '}{items[1]}"
    sep = "; " if nested else ", "
    last = "; and " if sep == "; " else " and "
    return sep.join(items[:-1]) + last + items[-1]


def join_xplanning(items: Sequence[str]) -> str:
    """The original's lists: "a", "a, and b", "a, b, and c"."""
    items = list(items)
    if len(items) <= 1:
        return "".join(items)
    return ", ".join(items[:-1]) + ", and " + items[-1]


def sentence(text: str) -> str:
    """``text`` capitalised, with a full stop."""
    return text[:1].upper() + text[1:] + "."
