"""The error a user can fix by changing an input: a params.yaml value or a data file.

Stages show it as one line naming the key or file, without a traceback
(``stages.common``); any other exception is a bug and keeps its traceback.
"""


class InputError(ValueError):
    """A configuration or data input is invalid; the message names the key or file."""
