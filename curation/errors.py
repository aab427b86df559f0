"""One error base for the library; the CLI and the app turn these into one-line messages."""

from __future__ import annotations


class CurationError(Exception):
    """Base of every error a user can cause or fix."""


class ProjectNotFound(CurationError):
    """The directory is not a maction project (no maction.toml)."""


class ProjectExists(CurationError):
    """``init`` on a directory that already holds a project."""


class ConfigError(CurationError):
    """maction.toml or an environment override is invalid."""


class SchemaVersionError(CurationError):
    """The database was made by a newer version of the tool."""


class UserError(CurationError):
    """A user cannot be created, found or changed as asked."""


class PermissionDenied(CurationError):
    """The user lacks the role this operation needs."""


class AssignmentError(CurationError):
    """An annotation cannot be opened, saved or submitted for this user and item."""


class ItemFull(AssignmentError):
    """The item already has the configured number of submitted annotations."""


class ValidationFailed(CurationError):
    """Input (an annotation, a metadata row, an import line) does not satisfy the contract."""


class IngestError(CurationError):
    """An ingest cannot start (e.g. the metadata file is unreadable)."""
