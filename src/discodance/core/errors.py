"""The errors discodance raises for bad input. The CLI prints them as one line and exits non-zero."""


EXIT_INTERRUPTED = 130  # the exit code of a command stopped by Ctrl-C (after its checkpoint)


class DiscoDanceError(Exception):
    """Base class: a problem the user can fix; the message names it and the way out."""


class ConfigError(DiscoDanceError):
    """An unknown name or an impossible value in the configuration or the command line."""


class MazeFileError(DiscoDanceError):
    """A malformed maze map; the message names the line and column."""


class CheckpointError(DiscoDanceError):
    """A missing, corrupt or mismatched checkpoint or run directory."""


class TrainingDiverged(DiscoDanceError):
    """A NaN or infinity appeared in training; the last good checkpoint is kept."""


class RunLocked(DiscoDanceError):
    """The run directory is being written by another process."""


class RunFileError(DiscoDanceError):
    """A run's file that cannot be read: undecodable, malformed JSON or CSV; the message names
    the file (and line) and what to do."""


class RunInterrupted(KeyboardInterrupt):
    """Ctrl-C stopped a command; the message says what was saved and how to go on."""
