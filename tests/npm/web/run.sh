#!/usr/bin/env bash
# Runs one of the web tests (a Node script beside this one) with the npm
# packages of tests/npm; exit 77 (CTest: skipped), saying so, when Node.js or
# those packages are not installed (scripts/install-npm installs them).
#   run.sh SCRIPT.mjs ARGS...
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
if ! command -v node >/dev/null; then
  echo "SKIPPED: Node.js is not installed (scripts/install-npm installs it)"
  exit 77
fi
if [[ ! -d $here/../node_modules/@foxglove/ws-protocol || ! -d $here/../node_modules/puppeteer-core ]]; then
  echo "SKIPPED: the npm packages of tests/npm are not installed (scripts/install-npm)"
  exit 77
fi
script=$1
shift
exec node "$here/$script" "$@"
