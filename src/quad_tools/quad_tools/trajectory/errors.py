"""The one error of the trajectory package; the command line turns it into CliError."""


class TrajectoryError(ValueError):
    """A trajectory that cannot be read, associated, aligned or scored: one line saying why."""
