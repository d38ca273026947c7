"""Shared pytest configuration: the harness fixtures come from the vs_harness plugin (vs_bringup.testing)."""
import os

os.environ.setdefault("HOME", "/tmp")
