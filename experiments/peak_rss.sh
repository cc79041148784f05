#!/usr/bin/env bash
# Peak RSS of a worker on each thesis job (one seed), measured with
# /usr/bin/time -v around the worker process (the coordinator starts the
# worker through HAPF_WORKER), beside the up-front memory estimate of the
# same job (proto/src/resources.rs). Not a test: it prints the figures for
# the README's Performance section; the estimate should be within a factor
# of 2 of the measurement.
#
# The estimates are read from the refusal that validation prints when
# [service].max_job_memory is 1 byte (it lists every job with its estimate),
# so they come from the same code path that plan and run use.
#
#   experiments/peak_rss.sh          (needs /usr/bin/time: apt-get install time)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --bins >/dev/null
bin="${CARGO_TARGET_DIR:-$PWD/target}/release"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cat > "$tmp/wrap.sh" <<WRAP
#!/usr/bin/env bash
# The worker's parent is /usr/bin/time here, so drop --coordinator-pid.
args=(); skip=0
for a in "\$@"; do
  if [[ \$skip == 1 ]]; then skip=0; continue; fi
  if [[ \$a == --coordinator-pid ]]; then skip=1; continue; fi
  args+=("\$a")
done
exec /usr/bin/time -v -o "\$RSS_OUT" "$bin/worker" "\${args[@]}"
WRAP
chmod +x "$tmp/wrap.sh"
printf '%-28s %14s %14s %7s\n' "methods" "estimate" "peak RSS" "ratio"
for methods in '"harmonic", "offline", "online"' '"rrt_star"' '"optimal"'; do
  sed -e 's/^seeds = .*/seeds = [0]/' -e "s|^workspace = .*|workspace = \"$PWD/experiments/workspaces/thesis_square.toml\"|" \
      -e "s/^methods = .*/methods = [$methods]/" experiments/thesis.toml > "$tmp/job.toml"
  # The estimate: refused at a limit of 1 byte, the message lists the job.
  printf '\n[service]\nmax_job_memory = 1\n' >> "$tmp/job.toml"
  est=$("$bin/coordinator" plan "$tmp/job.toml" --out "$tmp/never" 2>&1 | sed -n 's/.*: estimate \([0-9.]* [kMGT]*B\).*/\1/p' | head -1 || true)
  sed -i '/^max_job_memory = 1$/d' "$tmp/job.toml"
  rm -rf "$tmp/out"
  RSS_OUT="$tmp/rss.txt" HAPF_WORKER_THREADS=1 HAPF_WORKER="$tmp/wrap.sh" "$bin/coordinator" run "$tmp/job.toml" --workers 1 --out "$tmp/out" >/dev/null 2>&1
  kb=$(grep -h 'Maximum resident' "$tmp/rss.txt" | awk '{print $NF}')
  awk -v m="$methods" -v e="$est" -v kb="$kb" 'BEGIN {
    split(e, p, " "); s = p[1] * (p[2] == "kB" ? 1e3 : p[2] == "MB" ? 1e6 : p[2] == "GB" ? 1e9 : 1e12);
    gsub(/"/, "", m); printf "%-28s %14s %11.1f MB %7.2f\n", m, e, kb * 1024 / 1e6, s / (kb * 1024) }'
done
