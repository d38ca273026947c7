"""Shared pytest configuration: the harness fixtures come from the vs_harness plugin (vs_testing.plugin); the hooks
below sort every test into its tier (make test-fast / test / test-long / check-docs) by the markers that
vs_testing.tiers sets, and fail a test that starts a process without being marked ``process`` or ``graph``."""

import os

from vs_testing.tiers import (  # noqa: F401 - pytest finds its hooks by name in this module
    pytest_collection_modifyitems,
    pytest_runtest_call,
    pytest_runtest_setup,
    pytest_runtest_teardown,
)

os.environ.setdefault("HOME", "/tmp")
