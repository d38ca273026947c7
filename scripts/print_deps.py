"""Print the pinned runtime and test dependencies of pyproject.toml, one per line (used by the Makefile)."""
import pathlib
import tomllib

root = pathlib.Path(__file__).resolve().parent.parent
project = tomllib.loads((root / "pyproject.toml").read_text())["project"]
for dep in project["dependencies"] + project["optional-dependencies"]["test"]:
    print(f"'{dep}'")
