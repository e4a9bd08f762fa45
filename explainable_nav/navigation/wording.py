"""How the navigation domain's QAs are said: the data the domain-free verbaliser is given.

The number formats are the original implementation's rounding (whole seconds, one decimal for
collisions, whole penalty points); the vocabulary gives the words the QA definitions leave out
(an intrusiveness level counts locations, "at 5 locations"; the xplanning style's travel time
"takes" seconds).

>>> from explainable_nav.core.model import QA
>>> from explainable_nav.explain.verbalize import format_value
>>> format_value(QA("travel_time", "standard", unit="second"), 165.5, NAV_WORDING)
'166'
"""

from __future__ import annotations

from explainable_nav.explain.verbalize import NumberFormat, Wording

# The original's rounding for the navigation QAs; any other QA gets the verbaliser's default.
NUMBER_FORMATS: dict[str, NumberFormat] = {
    "travel_time": NumberFormat(decimals=0, event_decimals=0),
    "collision": NumberFormat(decimals=1, event_decimals=1),
    "intrusiveness": NumberFormat(decimals=0, event_decimals=0),
}
# Words the navigation QAs need that a QA definition may leave out; QA fields win.
VOCABULARY: dict[str, dict[str, str]] = {
    "travel_time": {"unit": "second", "verb": "take"},
    "collision": {"event": "collision"},
    "intrusiveness": {"occurrence": "location", "preposition": "at"},
}
NAV_WORDING = Wording(NUMBER_FORMATS, VOCABULARY)
