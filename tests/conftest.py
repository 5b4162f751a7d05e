"""Fixtures the test files share. The scenes themselves are plain functions in scenes.py."""

from __future__ import annotations

from pathlib import Path

import pytest


@pytest.fixture
def write_scene(tmp_path):
    """write_scene(text, name="scene.toml"): the scene file tmp_path/name holding text (UTF-8),
    as a user hands it to the command line or a benchmark; returns its path."""

    def write(text: str, name: str = "scene.toml") -> Path:
        path = tmp_path / name
        path.write_text(text, encoding="utf-8")
        return path

    return write
