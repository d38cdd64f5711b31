#!/usr/bin/env bash
# One-time set-up of a machine for uavreg; safe to run again (does nothing
# when everything is there). The default build needs only the Rust toolchain
# (cargo, with rustfmt and clippy for the tests).
set -euo pipefail
if ! command -v cargo >/dev/null 2>&1; then
  echo "setup: cargo not found; install the Rust toolchain (rustup) first" >&2
  exit 1
fi
for component in rustfmt clippy; do
  if ! cargo "${component/rustfmt/fmt}" --version >/dev/null 2>&1; then
    if command -v rustup >/dev/null 2>&1; then
      rustup component add "$component"
    else
      echo "setup: cargo $component is missing and rustup is not there to add it" >&2
      exit 1
    fi
  fi
done
