"""Shared pytest configuration: the harness fixtures come from the vs_harness plugin (vs_testing.plugin)."""

import os

os.environ.setdefault("HOME", "/tmp")
