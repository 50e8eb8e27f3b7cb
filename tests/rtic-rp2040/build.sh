#!/usr/bin/env bash
# Builds this board integration for its target and checks its sizes (scripts/boards/build.sh).
# Usage: bash tests/rtic-rp2040/build.sh [LAWER_BIN [SNAPSHOT RETURN_FILE]]
exec bash "$(dirname "$0")/../../scripts/boards/build.sh" rp2040 "$@"
