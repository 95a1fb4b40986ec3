"""Named exceptions of the bag layer.

Every message is one line that names the file (or topic) and says what is wrong, so the command
line tools can print ``str(error)`` and exit without a traceback.
"""

from __future__ import annotations


class BagError(Exception):
    """Base class of every error raised by :mod:`track_twin.bag`."""


class BagNotFoundError(BagError):
    """The bag directory or MCAP file does not exist (or holds no ``.mcap`` file)."""


class NotAnMcapError(BagError):
    """The file exists but does not start with the MCAP magic and a header record."""


class BagTruncatedError(BagError):
    """The file ends inside a record: the writer was killed or the copy was cut short."""


class BagCorruptError(BagError):
    """A record is damaged: bad length, CRC mismatch, undecompressable chunk, bad summary."""


class MissingTopicsError(BagError):
    """Topics asked for are not in the bag."""


class SchemaError(BagError):
    """A message definition cannot be found, parsed or used to decode a message."""


class BagWriteError(BagError):
    """The writer was used wrongly (unknown topic, closed bag, time 0) or the disk refused."""


class BagExistsError(BagWriteError):
    """The output bag directory already exists and is not empty."""
