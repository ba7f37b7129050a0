#!/usr/bin/env bash
# Print the path of a working Python 3.12 interpreter (LeRobot 0.6.1 needs 3.12), or explain and fail.
set -u
candidates=(python3.12 "${HOME:-/root}"/.pyenv/versions/3.12*/bin/python3.12
  /usr/local/bin/python3.12 /usr/bin/python3.12)
for c in "${candidates[@]}"; do
  if out=$("$c" -c 'import sys; assert sys.version_info[:2] == (3, 12); print(sys.executable)' 2>/dev/null); then
    echo "$out"; exit 0
  fi
done
if command -v pyenv >/dev/null 2>&1; then
  v=$(pyenv versions --bare 2>/dev/null | grep -E '^3\.12' | tail -n1)
  if [ -n "$v" ]; then PYENV_VERSION="$v" pyenv which python3.12 && exit 0; fi
fi
echo "error: Python 3.12 not found; install it (e.g. 'apt-get install python3.12' or" \
  "'pyenv install 3.12') and retry." >&2
exit 1
