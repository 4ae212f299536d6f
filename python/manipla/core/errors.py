"""The base classes of the errors manipla raises on purpose.

Every package's own errors derive from ManiplaError, so a program using
several packages can catch them all; an error in what a user gave (a file,
a field, an argument) is also an InputError, a ValueError whose message
starts with the field ("facelets: 53 characters, need 54"), which the
command line prints as `error: <message>` with exit status 2.
"""

from __future__ import annotations


class ManiplaError(Exception):
    """An error manipla raises on purpose (not a bug): its message says what and why."""


class InputError(ManiplaError, ValueError):
    """A user's input cannot be used: the message names the field, then the reason."""
