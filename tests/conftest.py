"""Shared fixtures: real houses built once per test session with the real pipeline."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from pathlib import Path

import pytest

from core.config import compose_config


@pytest.fixture(scope="session")
def coacd_cache(tmp_path_factory) -> Path:
    """A private, initially empty CoACD cache so tests see cold builds and cache hits."""
    d = tmp_path_factory.mktemp("coacd_cache")
    os.environ["MUJOCO_VLN_CACHE"] = str(d)
    return d / "coacd"


@pytest.fixture(scope="session")
def gen_cfg():
    return compose_config("generate")


@pytest.fixture(scope="session")
def houses20(tmp_path_factory, coacd_cache, gen_cfg) -> Path:
    """Seeds 0-19 with the default configuration, built by the batch builder (2 processes)."""
    from scenes.batch import build_many

    out = tmp_path_factory.mktemp("houses20")
    build_many(list(range(20)), out, gen_cfg, workers=2, progress=False)
    return out


@pytest.fixture(scope="session")
def house(houses20) -> Path:
    """One small built house (5 rooms) for tests that need a scene."""
    return houses20 / "house_0011"


@pytest.fixture(scope="session")
def tiny_dataset(tmp_path_factory, coacd_cache) -> Path:
    """The r2r_tiny dataset built once per session (3 houses); tests must not modify it."""
    from suite.build import build
    from core.config import compose_config

    d = tmp_path_factory.mktemp("tiny_data")
    build(compose_config("build", ["dataset=r2r_tiny", f"data_dir={d}"]), progress=False)
    return d
