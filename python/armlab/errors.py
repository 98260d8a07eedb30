"""The package's exceptions: one small hierarchy, each carrying the peer's own message."""

from __future__ import annotations


class ArmlabError(Exception):
    """Base of every error this package raises."""


class LinkError(ArmlabError):
    """A connection could not be made, closed, or gave no answer in time."""


class ProtocolError(ArmlabError):
    """A peer sent bytes that are not the protocol: a frame too long, a message that does not
    parse, an answer to another request."""


class CommandRejected(ArmlabError):
    """armlab-controller refused a command.

    Attributes:
        code: the controller's ErrorCode name (``INVALID_ARGUMENT``, ``NOT_ALLOWED``,
            ``LOCKED``, ``BUS_ERROR``, ``VERSION_MISMATCH``, ``NO_HELLO``, ``UNAUTHENTICATED``).
        message: the controller's own words, e.g. "waypoint 3: elbow 1.92 rad exceeds upper
            limit 1.62 rad".
    """

    def __init__(self, code: str, message: str) -> None:
        super().__init__(f"armlab-controller refused ({code}): {message}")
        self.code = code
        self.message = message


class AuthenticationError(CommandRejected):
    """No token, or a token that does not answer the controller's challenge."""


class CommandLocked(CommandRejected):
    """Another client holds the controller's command lock."""


class TwinError(ArmlabError):
    """armlab-hil refused a control request; the message is the emulator's."""

    def __init__(self, message: str) -> None:
        super().__init__(f"armlab-hil: {message}")
        self.message = message


class StreamError(ArmlabError):
    """A camera frame that cannot be served: images not aligned, sizes that disagree."""
