#!/usr/bin/env bash
# Installs the Debian 12 packages flexvi builds on (scripts/debian-packages.txt), then
# configures and builds it in build/.
set -euo pipefail
cd "$(dirname "$0")/.."
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
missing=""
for p in $(cat scripts/debian-packages.txt); do dpkg -s "$p" >/dev/null 2>&1 || missing="$missing $p"; done
if [ -n "$missing" ]; then
  $SUDO apt-get update -qq
  # shellcheck disable=SC2086
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq $missing
fi
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)"

# The Python module: build/python/flexvi is put on the path of Debian's python3 (the one it
# is built for) and of the python3 first on PATH when that is another interpreter of the same
# version (e.g. pyenv's), by a flexvi.pth file in its site-packages (docs/python.md).
PYDIR="$(pwd)/build/python"
want=$(/usr/bin/python3 -c 'import sys; print("%d.%d" % sys.version_info[:2])')
for py in /usr/bin/python3 "$(command -v python3 || true)"; do
  [ -n "$py" ] && [ -x "$py" ] || continue
  [ "$("$py" -c 'import sys; print("%d.%d" % sys.version_info[:2])')" = "$want" ] || continue
  site=$("$py" -c 'import site; print(site.getsitepackages()[0])')
  if [ "$(id -u)" -ne 0 ] && [ ! -w "$site" ]; then site=$("$py" -c 'import site; print(site.getusersitepackages())'); fi
  mkdir -p "$site"
  echo "$PYDIR" >"$site/flexvi.pth"
done
/usr/bin/python3 -c "import flexvi" || { echo "setup: the Python module does not import" >&2; exit 1; }
