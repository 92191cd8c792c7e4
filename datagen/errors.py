"""User-facing errors.

Any problem with what a user gave us (a file, a flag, a parameter) is raised as
``InputError``. The CLI turns it into one line on stderr and exit code 2; library
callers get an ordinary ``ValueError`` subclass.
"""


class InputError(ValueError):
    """Bad user input: the message names the offending field and says what is wrong."""
