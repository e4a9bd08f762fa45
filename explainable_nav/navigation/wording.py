"""How the navigation domain's QAs are said: the data the domain-free verbaliser is given.

The number formats are the original implementation's rounding (whole seconds, one decimal for
collisions, whole penalty points); the vocabulary gives the words the QA definitions leave out
(an intrusiveness level counts locations, "at 5 locations"; the xplanning style's travel time
"takes" seconds).

>>> from explainable_nav.core.model import QA
>>> from explainable_nav.explain.words import format_value
>>> format_value(QA("travel_time", "standard", unit="second"), 165.5, NAV_WORDING)
'166'
"""

from __future__ import annotations

from explainable_nav.explain.number_format import NumberFormat
from explainable_nav.explain.words import Wording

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
# How a change on the robot's route is told when a re-plan is explained; the kinds are
# navigation.change.ChangeKind's values, a "<kind>_run" tells consecutive corridors with one change.
CHANGE_WORDS: dict[str, str] = {
    "density": "the corridor {element} is now {after}",
    "density_run": "the corridors from {first} to {last} are now {after}",
    "corridor_removed": "the corridor {element} is gone",
    "corridor_removed_run": "the corridors from {first} to {last} are gone",
    "length": "the corridor {element} is now {after} m long instead of {before} m",
    "area": "{element} is now {after_article} area",
    "location_removed": "{element} is no longer free",
    "elsewhere": "the map changed away from my old route",
}
# How a density reads after "is now" (area kinds read as they are: "a private area").
CHANGE_VALUES: dict[str, str] = {"clear": "clear", "sparse": "partly blocked by obstacles",
                                 "dense": "dense with obstacles"}
NAV_WORDING = Wording(NUMBER_FORMATS, VOCABULARY, CHANGE_WORDS, CHANGE_VALUES)
# On a lattice roadmap an intrusiveness level counts metres driven in its kind of area, not lattice
# points (navigation.lattice_facts.metre_events): "somewhat intrusive for 25 metres".
LATTICE_WORDING = Wording(NUMBER_FORMATS, {**VOCABULARY, "intrusiveness": {"occurrence": "metre",
                                                                         "preposition": "for"}},
                          CHANGE_WORDS, CHANGE_VALUES)
