"""Print the pinned runtime, test and lint dependencies of pyproject.toml, one per line (used by the Makefile)."""

import pathlib
import tomllib

root = pathlib.Path(__file__).resolve().parent.parent
project = tomllib.loads((root / "pyproject.toml").read_text())["project"]
extras = project["optional-dependencies"]
for dep in project["dependencies"] + extras["test"] + extras["lint"]:
    print(f"'{dep}'")
