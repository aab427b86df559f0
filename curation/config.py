"""Reading and writing ``maction.toml``, with ``MACTION_<SECTION>_<KEY>`` environment overrides."""

from __future__ import annotations

import os
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import tomlkit
from pydantic import BaseModel, ValidationError

from curation.errors import ConfigError
from schemas.config import ProjectConfig

CONFIG_FILE = "maction.toml"
ENV_PREFIX = "MACTION_"


def default_config_text(config: ProjectConfig | None = None) -> str:
    """A commented ``maction.toml``: every setting with its description, so the file documents itself."""
    config = config or ProjectConfig()
    doc = tomlkit.document()
    doc.add(tomlkit.comment("maction-curation project configuration. Each setting is described above it."))
    doc.add(tomlkit.comment("Any setting can be overridden by the environment: MACTION_<SECTION>_<KEY>."))
    for section_name in ProjectConfig.model_fields:
        section: BaseModel = getattr(config, section_name)
        table = tomlkit.table()
        for key, info in type(section).model_fields.items():
            value = section.model_dump(mode="json")[key]
            table.add(tomlkit.comment(info.description or ""))
            table.add(key, value)
        doc.add(tomlkit.nl())
        doc.add(section_name, table)
    return tomlkit.dumps(doc)


def _coerce_env(value: str) -> Any:
    try:
        return tomllib.loads(f"v = {value}")["v"]
    except tomllib.TOMLDecodeError:
        return value


def _env_overrides(environ: Mapping[str, str]) -> dict[str, dict[str, Any]]:
    overrides: dict[str, dict[str, Any]] = {}
    for section_name, field in ProjectConfig.model_fields.items():
        model = field.annotation
        assert isinstance(model, type) and issubclass(model, BaseModel)
        for key in model.model_fields:
            env_name = f"{ENV_PREFIX}{section_name}_{key}".upper()
            if env_name in environ:
                overrides.setdefault(section_name, {})[key] = _coerce_env(environ[env_name])
    return overrides


def load_config(project_dir: Path, environ: Mapping[str, str] | None = None) -> ProjectConfig:
    """The project's settings: file values, then environment overrides, validated."""
    path = project_dir / CONFIG_FILE
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError as e:
        raise ConfigError(f"{path} not found") from e
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{path} is not valid TOML: {e}") from e
    for section, values in _env_overrides(os.environ if environ is None else environ).items():
        data.setdefault(section, {}).update(values)
    try:
        return ProjectConfig.model_validate(data)
    except ValidationError as e:
        first = e.errors()[0]
        where = ".".join(str(p) for p in first["loc"])
        raise ConfigError(f"{path}: {where}: {first['msg']}") from e
