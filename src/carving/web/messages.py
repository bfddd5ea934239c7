"""The page's one-line messages of errors, as the command line words them.

The command line names an option by its flag (``--slope``); the page names it as its URL
does (``slope``), and drops the flags the model's messages mention in brackets.
"""

from __future__ import annotations

import re

from carving.model.errors import ParameterError
from carving.model.spec_options import OptionError


def plain_message(err: ParameterError) -> str:
    """The one-line message of an error, with the option named as in the URL (and without
    the command line's flags, which the model's messages mention in brackets)."""
    if isinstance(err, OptionError):
        text = err.render(str) if err.option else str(err)
    else:
        text = str(err)
    return re.sub(r" \(--[a-z0-9-]+(?: [^()]*)?\)", "", text)


def error_text(err: Exception) -> str:
    """:func:`plain_message` of a :class:`ParameterError`, else the error's own line."""
    if isinstance(err, ParameterError):
        return plain_message(err)
    return str(err).splitlines()[0] if str(err) else type(err).__name__
