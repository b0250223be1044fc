"""Errors of the bag tools: every one names the file and what is wrong with it."""

from __future__ import annotations

from pathlib import Path


class BagError(Exception):
    """A bag (or one of its files) cannot be read, written or used as asked.

    Args:
        path: the bag directory or file concerned.
        cause: what is wrong, in words a user can act on.
    """

    def __init__(self, path: str | Path, cause: str) -> None:
        """Compose ``"<path>: <cause>"``, on one line (a parser's message may span several)."""
        if "\n" in cause:
            cause = " ".join(cause.split())
        super().__init__(f"{path}: {cause}")
        self.path = Path(path)
        self.cause = cause


class UnknownTypeError(LookupError):
    """No definition of a message type was found (neither registered nor on the ament index)."""

    def __init__(self, msgtype: str, searched: str) -> None:
        """Compose the message from the type name and where it was looked for."""
        super().__init__(f"unknown message type {msgtype!r} (looked in {searched})")
        self.msgtype = msgtype
