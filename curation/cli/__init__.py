"""The ``maction`` command: a thin skin over the library. Each command parses options, makes one library
call and turns library errors into one clear line on stderr with a non-zero exit code."""

from curation.cli import app_commands, curation_commands, project_commands, publish_commands  # noqa: F401
from curation.cli.base import EXIT_PARTIAL, cli, main

__all__ = ["EXIT_PARTIAL", "cli", "main"]
