"""The harness plugin (vs_testing.plugin, loaded into every pytest run in the venv) changes nothing until one of
its fixtures is used, and a fixture puts the environment back at teardown."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from vs_testing import plugin


@pytest.mark.process
def test_loading_and_configuring_the_plugin_leaves_the_environment_alone():
    code = (
        "import json, os, sys\n"
        "before = dict(os.environ)\n"
        "import vs_testing.plugin as p\n"
        "class Config:\n"
        "    def addinivalue_line(self, *a): pass\n"
        "p.pytest_configure(Config())\n"
        "print(json.dumps({'changed': sorted(k for k in set(before) | set(os.environ)\n"
        "                                    if before.get(k) != os.environ.get(k)),\n"
        "                  'rclpy': 'rclpy' in sys.modules}))\n"
    )
    env = {k: v for k, v in os.environ.items() if k not in ("FASTRTPS_DEFAULT_PROFILES_FILE", "RMW_IMPLEMENTATION")}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert json.loads(out.stdout) == {"changed": [], "rclpy": False}


def test_restore_environment_undoes_additions_changes_and_removals(monkeypatch):
    monkeypatch.setenv("VS_PLUGIN_TEST_KEEP", "a")
    monkeypatch.setenv("VS_PLUGIN_TEST_DROP", "b")
    before = dict(os.environ)
    os.environ["VS_PLUGIN_TEST_KEEP"] = "changed"
    os.environ["VS_PLUGIN_TEST_NEW"] = "new"
    del os.environ["VS_PLUGIN_TEST_DROP"]
    plugin._restore_environment(before)
    assert dict(os.environ) == before
