#!/usr/bin/env bash
# What PyPI cannot give, checked before the set-up starts: one line per missing piece, saying what to install.
# Usage: scripts/check_prereqs.sh PYTHON      (exit 1 when something is missing; notes go to stdout)
py="${1:-python3}"
fail=0
err() { echo "prerequisite missing: $*" >&2; fail=1; }
if ! command -v "$py" >/dev/null 2>&1 || ! "$py" -c 'import sys' >/dev/null 2>&1; then
  err "Python '$py' not found: install python3.12 (Ubuntu 24.04) or python3.11 (Debian 12), or pass PYTHON=/path/to/python3"
  exit 1
fi
ver=$("$py" -c 'import sys; print("%d.%d" % sys.version_info[:2])')
case "$ver" in
  3.11|3.12) ;;
  *) err "Python $ver ('$py'): the suite supports 3.11 and 3.12 (the ROS 2 Jazzy wheels' CPython versions); pass PYTHON=python3.12 or PYTHON=python3.11" ;;
esac
"$py" -c 'import venv, ensurepip' >/dev/null 2>&1 || \
  err "'$py -m venv' cannot work (no venv/ensurepip module): apt-get install python$ver-venv"
"$py" -c 'import sysconfig, os, sys; h = sysconfig.get_paths()["include"]; sys.exit(not os.path.isfile(os.path.join(h, "Python.h")))' \
  || err "no Python.h for Python $ver (the message build compiles against it): apt-get install python$ver-dev"
command -v cc >/dev/null 2>&1 || command -v gcc >/dev/null 2>&1 || err "no C compiler (cc): apt-get install build-essential"
command -v c++ >/dev/null 2>&1 || command -v g++ >/dev/null 2>&1 || err "no C++ compiler (c++): apt-get install build-essential"
command -v make >/dev/null 2>&1 || err "no make: apt-get install make"
command -v cmake >/dev/null 2>&1 || echo "note: no cmake on PATH: cmake from PyPI (requirements-build.txt) is installed into the venv"
[ "$ver" = "3.12" ] && echo "note: Python 3.12: pybullet 3.2.7 has no wheel for it; pip compiles it from its sdist (tens of minutes on 2 cores, once: pip caches the wheel)"
exit $fail
