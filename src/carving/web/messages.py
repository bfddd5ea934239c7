"""The page's one-line messages of errors, as the command line words them.

The command line names an option by its flag (``--slope``); the page names it as its URL
does (``slope``), and drops the flags the model's messages mention in brackets.  An error
of the model (not of an option) names the Python API's parameter (``initial_speed``): the
page names the option that sets it (``v0``, :mod:`carving.model.option_names`).
"""

from __future__ import annotations

import re

from carving.model.errors import ParameterError
from carving.model.option_names import SPEC_OPTION_OF, spec_option_of
from carving.model.spec_options import OptionError, replace_word


def plain_message(err: ParameterError) -> str:
    """The one-line message of an error, with the option named as in the URL (and without
    the command line's flags, which the model's messages mention in brackets)."""
    if isinstance(err, OptionError):
        text = err.render(str) if err.option else str(err)
    else:
        text = _named_by_option(err)
    return re.sub(r" \(--[a-z0-9-]+(?: [^()]*)?\)", "", text)


def _named_by_option(err: ParameterError) -> str:
    """A model error's message with its parameters named by the run options."""
    renamed = getattr(err, "cli_message", None)  # an error naming several (ResourceError)
    if callable(renamed):
        return str(renamed(dict(SPEC_OPTION_OF)))
    text = err.requirement
    if str(err) != f"{err.parameter} {text}":  # an error with its own wording: kept
        return str(err)
    for other in sorted(err.mentions, key=len, reverse=True):
        text = replace_word(text, other, spec_option_of(other))
    return f"{spec_option_of(err.parameter)} {text}"


def error_text(err: Exception) -> str:
    """:func:`plain_message` of a :class:`ParameterError`, else the error's own line."""
    if isinstance(err, ParameterError):
        return plain_message(err)
    return str(err).splitlines()[0] if str(err) else type(err).__name__
