"""Shared fixtures: small cameras keep TinyRenderer cheap in tests."""

from __future__ import annotations

import pytest

import socialpoint

SMALL = {"camera_width": 156, "camera_height": 116}


@pytest.fixture
def make_env():
    """Factory of small environments that are closed after the test."""
    made = []

    def factory(**kwargs):
        options = {**SMALL, **kwargs}
        env = socialpoint.parallel_env(**options)
        made.append(env)
        return env

    yield factory
    for env in made:
        env.close()
