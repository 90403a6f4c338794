"""The ``igtbench`` command line. Only this package wires the parts together: ``common`` holds
the app and the option helpers, ``options`` the shared options, ``single``, ``stages`` and
``teleop`` the commands, this module the entry point and its error handling."""

from __future__ import annotations

import logging
import sys

from igtbench.threads import one_blas_thread

one_blas_thread()  # before the commands' imports load numpy's BLAS (igtbench.threads says why)

import typer  # noqa: E402

from igtbench.cli import single, stages, teleop  # noqa: E402, F401  (registers the commands)
from igtbench.cli.common import app  # noqa: E402
from igtbench.config import ConfigError  # noqa: E402

INTERRUPTED = "interrupted: finished runs are saved; rerun the same command to resume"


def _terminate(signum: int, frame: object) -> None:
    """SIGTERM (a scheduler's or a user's kill) ends the command like Ctrl-C: workers are stopped,
    finished runs stay saved."""
    raise KeyboardInterrupt


def main() -> None:
    """Entry point: bad input (a config error, a bad option, an unusable path) becomes one line on
    stderr and exit status 2; Ctrl-C or SIGTERM exits 130 with the resume hint."""
    import signal

    try:  # typer >= 0.25 carries its own click
        from typer._click.exceptions import ClickException, NoArgsIsHelpError
    except ImportError:  # pragma: no cover - older typer on the stock click
        from click.exceptions import ClickException, NoArgsIsHelpError  # type: ignore[assignment]  # the same classes

    logging.basicConfig(level=logging.WARNING, format="%(levelname)s: %(message)s")
    signal.signal(signal.SIGTERM, _terminate)
    try:
        # Not standalone: errors reach the handlers below. typer turns a KeyboardInterrupt into
        # the return value 130 (and an explicit exit into its code).
        code = app(standalone_mode=False)
        if code == 130:
            raise KeyboardInterrupt
        if isinstance(code, int) and code != 0:
            sys.exit(code)
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        sys.exit(2)
    except (KeyboardInterrupt, typer.Abort):
        # The finished runs are saved: a repeated Ctrl-C or SIGTERM during the exit (threads
        # joined, the interpreter shut down) must not turn exit status 130 into a death by signal.
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        print(INTERRUPTED, file=sys.stderr)
        sys.exit(130)
    except typer.Exit as exc:
        sys.exit(exc.exit_code)
    except NoArgsIsHelpError as exc:
        exc.show()
        sys.exit(0)
    except ClickException as exc:  # a bad or missing option, an unknown command: one line
        print(f"error: {exc.format_message()}", file=sys.stderr)
        sys.exit(2)
    except OSError as exc:  # e.g. a path too long, a full disk: name the file, no traceback
        print(f"error: {os_error_line(exc)}", file=sys.stderr)
        sys.exit(2)


def os_error_line(exc: OSError) -> str:
    """One line for an OS error: the file (both, for a rename), the reason and its errno name
    (``out/metrics.csv: No space left on device (ENOSPC)``)."""
    import errno

    where = "".join(f"{f}: " for f in (exc.filename, exc.filename2) if f)
    name = errno.errorcode.get(exc.errno or 0)
    reason = exc.strerror or str(exc) or type(exc).__name__
    return f"{where}{reason}" + (f" ({name})" if name and name not in reason else "")
