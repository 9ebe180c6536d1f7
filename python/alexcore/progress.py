"""Progress lines on stderr, for the long work (fits, diagnosis, batch simulation, tracking)."""
import sys


def say(message: str) -> None:
    """One progress line, text and newline in one write: a Ctrl-C between the two (print writes
    them apart) left the interrupt's message on the end of the progress line."""
    sys.stderr.write(f"{message}\n")
    sys.stderr.flush()
