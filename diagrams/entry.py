"""The `contour` console script: diagrams.cli's main, started so that a Ctrl-C (or
SIGTERM) while the modules load (pydrake takes a second or two) is one line and exit
130, not a traceback from inside an import.

The signals are blocked while the modules load: pydrake's initialisation, interrupted,
prints its own critical log and C++ traceback. A signal that came meanwhile is delivered
when they are unblocked, at most the import's time late."""

import signal
import sys

EXIT_INTERRUPTED = 130  # as diagrams.outputs says; not imported, so nothing loads first


def _interrupt(signum, frame):
    raise KeyboardInterrupt  # SIGTERM is treated as Ctrl-C


def main() -> int:
    signal.signal(signal.SIGINT, _interrupt)
    signal.signal(signal.SIGTERM, _interrupt)
    signals = {signal.SIGINT, signal.SIGTERM}
    try:
        signal.pthread_sigmask(signal.SIG_BLOCK, signals)
        from contour_tracking.diagrams.cli import main as cli_main

        signal.pthread_sigmask(signal.SIG_UNBLOCK, signals)  # a pending one raises here
    except KeyboardInterrupt:
        print("interrupted while starting: nothing was run", file=sys.stderr)
        return EXIT_INTERRUPTED
    return cli_main()


if __name__ == "__main__":
    sys.exit(main())
