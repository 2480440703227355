"""The one exception type the CLI turns into a one-line message and exit code 2."""


class UserError(Exception):
    """Bad input from the user: a scene file, a dump, an HDF5 file or a CLI argument.

    The message must name the file, field or value at fault.
    """
