"""Errors that reach the user as one line of text, never as a traceback."""


class CgfsError(Exception):
    """Base of every error cgfs reports to a user.

    The message is complete on its own: it names what is wrong, where it is
    (file, table, key) and, where one exists, the fix.  The command line prints
    it on one line and exits with :attr:`exit_code`.
    """

    exit_code = 2


class SceneError(CgfsError):
    """A scene file (or a scene built in Python) is malformed."""


class OptionsError(CgfsError):
    """A render option is out of range or of the wrong kind."""
