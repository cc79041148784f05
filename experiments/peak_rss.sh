#!/usr/bin/env bash
# Peak RSS of a worker on the thesis jobs (one seed), measured with
# /usr/bin/time -v around each worker process (the coordinator starts the
# worker through HAPF_WORKER). Not a test: it prints a number for the
# README's Performance section.
#
#   experiments/peak_rss.sh          (needs /usr/bin/time: apt-get install time)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --bins >/dev/null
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
exec /usr/bin/time -v -o "$tmp/rss.\$\$.txt" "$PWD/target/release/worker" "\${args[@]}"
WRAP
chmod +x "$tmp/wrap.sh"
sed -e 's/^seeds = .*/seeds = [0]/' -e "s|^workspace = .*|workspace = \"$PWD/experiments/workspaces/thesis_square.toml\"|" \
    experiments/thesis.toml > "$tmp/thesis1.toml"
HAPF_WORKER="$tmp/wrap.sh" ./target/release/coordinator run "$tmp/thesis1.toml" --workers 1 --out "$tmp/out" 2>&1 | tail -1
echo "worker peak RSS: $(grep -h 'Maximum resident' "$tmp"/rss.*.txt | awk '{print $NF}' | sort -n | tail -1) kB"
