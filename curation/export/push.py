"""``push_dataset``: publish an export folder as a Hugging Face dataset repository (private unless asked)."""

from __future__ import annotations

import os
from pathlib import Path

from curation.errors import CurationError

_TRUE = {"1", "on", "yes", "true"}


class PushError(CurationError):
    """An export cannot be published: not an export, offline, not authorised or the Hub refused it."""


def _offline() -> bool:
    """Offline as the Hub client sees it, or as the environment says now (the client reads it at import)."""
    from huggingface_hub import constants

    env = os.environ.get("HF_HUB_OFFLINE") or os.environ.get("TRANSFORMERS_OFFLINE") or ""
    return bool(constants.HF_HUB_OFFLINE) or env.strip().lower() in _TRUE


def _one_line(error: BaseException) -> str:
    lines = [line.strip() for line in str(error).splitlines() if line.strip()]
    return lines[0] if lines else type(error).__name__


def _explain(error: Exception, repo_id: str) -> str:
    """A one-line reason for a failed Hub call: the cause a user can act on, never a traceback."""
    from huggingface_hub.errors import (
        HfHubHTTPError,
        HFValidationError,
        LocalTokenNotFoundError,
        OfflineModeIsEnabled,
    )

    if isinstance(error, OfflineModeIsEnabled):
        return "the Hugging Face Hub is in offline mode (HF_HUB_OFFLINE is set); unset it to push"
    if isinstance(error, LocalTokenNotFoundError):
        return "no Hugging Face token: set HF_TOKEN or log in with `hf auth login`"
    if isinstance(error, HFValidationError):
        return f"invalid repository id {repo_id!r}: {_one_line(error)}"
    if isinstance(error, HfHubHTTPError):
        status = getattr(error.response, "status_code", None)
        if status in (401, 403):
            return (
                f"not authorised to write {repo_id} (HTTP {status}): check HF_TOKEN or `hf auth login`, "
                "and that the token has write access"
            )
        return (
            f"the Hub refused the push of {repo_id}"
            + (f" (HTTP {status})" if status else "")
            + (f": {_one_line(error)}")
        )
    return f"could not reach the Hugging Face Hub ({type(error).__name__}: {_one_line(error)})"


def check_export_folder(out: Path) -> None:
    """Refuse folders that are not exports, so a typo cannot publish an arbitrary directory."""
    if not out.is_dir():
        raise PushError(f"{out} is not a directory; export the dataset first with `maction export`")
    missing = [name for name in ("README.md", "data") if not (out / name).exists()]
    if missing or not any((out / "data").glob("*.parquet")):
        what = ", ".join(missing) if missing else "data/*.parquet"
        raise PushError(f"{out} is not a dataset export (no {what}); export it with `maction export` first")


def push_dataset(out: Path, repo_id: str, *, public: bool = False, token: str | None = None) -> str:
    """Create (or reuse) the dataset repo ``repo_id`` and upload ``out``; returns the repository URL.

    The token comes from ``token``, else ``HF_TOKEN``, else the stored ``hf auth login`` (the client's order).
    The repository is private unless ``public``; an existing repository keeps its visibility.
    """
    out = Path(out)
    check_export_folder(out)
    if _offline():
        raise PushError("the Hugging Face Hub is in offline mode (HF_HUB_OFFLINE is set); unset it to push")
    from huggingface_hub import HfApi

    api = HfApi(token=token)
    try:
        url = api.create_repo(repo_id, repo_type="dataset", private=not public, exist_ok=True)
        api.upload_folder(
            folder_path=str(out),
            repo_id=repo_id,
            repo_type="dataset",
            commit_message="Upload dataset exported by maction-curation",
        )
    except Exception as e:  # every failure of the two network calls becomes one line for the user
        raise PushError(f"push failed: {_explain(e, repo_id)}") from e
    return str(getattr(url, "url", url))
