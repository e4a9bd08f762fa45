"""The package's errors: one family, so a caller can tell "fix your input" from "try again later".

Every message names the place (a file and field, a parameter, a topic) and the fix.

- :class:`ExplainableNavError`: the base; the CLI turns any of them into one line on stderr
  and exit 2, and a ROS service answers with its message instead of crashing.
- :class:`InputError`: input that cannot be used (a file, a message, a parameter, a map).
  :class:`ModelError` is the kind where the input cannot become an MDP;
  :class:`~explainable_nav.navigation.map.MapError` (a map, a grid, a mask or a mission) is one of those.
  Input that is no model has its own kinds: :class:`OptionError` (a setting outside its allowed
  values, e.g. a style), :class:`FrameError` (a pose or grid in another frame than the planner's),
  :class:`PreferenceError` (a user's weights or profile that no plan can be judged by, or a
  chosen plan or route that is not there).
- :class:`ServiceUnavailable`: the input may be fine, but what answers it is not there yet:
  no map received, the planner not running or not answering in time.

>>> issubclass(ModelError, InputError) and issubclass(ServiceUnavailable, ExplainableNavError)
True
>>> issubclass(ServiceUnavailable, InputError), issubclass(FrameError, ModelError)
(False, False)
"""

from __future__ import annotations


class ExplainableNavError(Exception):
    """Base of every error this package raises on purpose."""


class InputError(ExplainableNavError, ValueError):
    """Input that cannot be used; the message names the field and the fix."""


class ModelError(InputError):
    """An MDP that cannot be built; the message names the place and the problem."""


class OptionError(InputError):
    """A setting (a parameter, a request field) that is not one of its allowed values."""


class FrameError(InputError):
    """A pose or a grid in another coordinate frame than the planner's."""


class PreferenceError(InputError):
    """A user's preference (weights, a profile, a chosen plan or route) that plans cannot be judged by."""


class ServiceUnavailable(ExplainableNavError, RuntimeError):
    """What a request needs is not available yet (no map, no plan, the planner does not answer)."""
