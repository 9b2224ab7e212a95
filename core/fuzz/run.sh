#!/usr/bin/env bash
# Runs each cargo-fuzz target of tr2-core for SECONDS (default 600) and prints libFuzzer's last
# status line per target. Needs the nightly toolchain and `cargo install cargo-fuzz`.
# Usage: core/fuzz/run.sh [SECONDS] [TARGET...]
set -euo pipefail
cd "$(dirname "$0")/.."
secs="${1:-600}"
shift || true
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(checkpoint task_id plan)
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-/var/cache/tr2-fuzz-target}"
for t in "${targets[@]}"; do
  mkdir -p "fuzz/corpus/$t"
  log="$CARGO_TARGET_DIR/fuzz-$t.log"
  # -rss_limit_mb: a checkpoint header that asks for a huge model must be refused, not allocated.
  cargo +nightly fuzz run "$t" -- -max_total_time="$secs" -rss_limit_mb=4096 -timeout=20 >"$log" 2>&1 \
    && status=ok || status="FAILED (see $log)"
  echo "$t: $status: $(grep -E '^(#[0-9]+|Done)' "$log" | tail -1)"
done
