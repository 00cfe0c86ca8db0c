"""The one exception type for user-facing errors (bad names, files, values)."""


class KicklabError(Exception):
    """A problem with the user's input; the CLI prints it as one line and exits 2."""
