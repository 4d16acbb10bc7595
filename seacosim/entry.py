"""The `seacosim` command's entry point: a Ctrl-C while the command's modules still import
(numpy, scipy, fmpy: a second or more) is one line and exit 130, not a traceback of import
frames (numpy turns an interrupt inside its own import into an ImportError)."""

import sys

from seacosim.interrupts import Terminated, behind, handled


def main(argv=None):
    try:
        with handled():  # a signal is recorded, however an import it interrupts reports it
            from seacosim.cli import main as command
    except (KeyboardInterrupt, ImportError) as error:
        interrupt = behind(error)
        if interrupt is None:
            raise
        print("seacosim: interrupted while starting", file=sys.stderr)
        return 143 if isinstance(interrupt, Terminated) else 130
    return command(argv)


if __name__ == "__main__":
    sys.exit(main())
