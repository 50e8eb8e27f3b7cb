#!/usr/bin/env bash
# The Python face's tests as CI runs them: a fresh virtual environment, the wheel built from
# this checkout (dev profile: optimised, reusing what `cargo test` built), the `lawer` binary
# the suite compares against, then pytest. Usage: bash scripts/python/test.sh [VENV]
set -euo pipefail
cd "$(dirname "$0")/../.."
venv="${1:-target/py-venv}"
rm -rf "$venv" target/wheels
python3 -m venv "$venv"
"$venv/bin/pip" install -q --upgrade pip >/dev/null
"$venv/bin/pip" install -q "maturin>=1.5,<2" numpy "gymnasium>=0.29" pytest
"$venv/bin/maturin" build -q --profile dev -m python/Cargo.toml -o target/wheels
"$venv/bin/pip" install -q --force-reinstall target/wheels/lawer-*.whl
cargo build -q -p lawer-trainer --bin lawer
venv_abs="$(cd "$venv" && pwd)"
(cd python/tests && LAWER_BIN="$PWD/../../target/debug/lawer" "$venv_abs/bin/pytest" -q -p no:cacheprovider)
