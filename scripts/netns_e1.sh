#!/usr/bin/env bash
# E1 across two "hosts": two Linux network namespaces joined by a veth pair, nothing shared but that link.
#
#   sudo scripts/netns_e1.sh [--loss PCT] [--rate KBIT] [--delay MS] [--one-host] [--transport udp|shm]
#                            [--duration S] [--out DIR] [--json FILE]
#
# Host A (netns vs_host_a, 10.77.0.1): vs-sim.   Host B (netns vs_host_b, 10.77.0.2): vs-recognition,
# vs-servo, vs-record. --one-host: all four on host A (the same namespaces, discovery and transport; only the
# link is not crossed), the baseline a network row is compared with. --transport shm (with --one-host only):
# the suite's default profile (shared memory within a host) instead of the UDP-only one.
# Discovery is limited to the link: ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET plus
# ROS_STATIC_PEERS=<the other host>, and VS_FASTDDS_PROFILE=udp (UDPv4 only, no shared memory; its socket
# buffers need net.core.rmem_max / wmem_max >= 4194304, checked below). Each node gets its parameters from a
# params file written from the e1_step scenario (as vs-run does).
# --loss PCT: every packet leaving either end is dropped with probability PCT % (nftables `numgen random`,
#   in both namespaces). --rate KBIT: `tc tbf` limits both ends of the link to KBIT kbit/s.
# --delay MS needs `tc netem`; a kernel without sch_netem (this one) -> exit 3 saying so.
# The sim stops itself after --duration sim seconds; then the others are stopped (SIGINT), the MCAP is
# analysed and one line "NETNS_RESULT {...}" (JSON: loss, rate, settling times, final error, missed commands,
# wall time) is printed (and written with provenance to --json FILE). Needs root, iproute2 and nftables
# (installed with apt-get if missing). Exit 0 when the run completed and converged, 1 otherwise, 3 when the
# kernel cannot emulate what was asked.
set -euo pipefail

DELAY=0 LOSS=0 RATE=0 DURATION=20 OUT="" KEEP=0 JSON="" ONE_HOST=0 TRANSPORT=udp
while [[ $# -gt 0 ]]; do
  case "$1" in
    --delay) DELAY="$2"; shift 2 ;;
    --loss) LOSS="$2"; shift 2 ;;
    --rate) RATE="$2"; shift 2 ;;
    --json) JSON="$2"; shift 2 ;;
    --duration) DURATION="$2"; shift 2 ;;
    --out) OUT="$2"; shift 2 ;;
    --keep) KEEP=1; shift ;;
    --one-host) ONE_HOST=1; shift ;;
    --transport) TRANSPORT="$2"; shift 2 ;;
    -h|--help) sed -n 2,22p "$0"; exit 0 ;;
    *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done

REPO="$(cd "$(dirname "$0")/.." && pwd)"
VENV="$REPO/.venv"
PY="$VENV/bin/python"
[[ $EUID -eq 0 ]] || { echo "netns_e1.sh: needs root (network namespaces)" >&2; exit 2; }
case "$TRANSPORT" in
  udp) PROFILE=udp ;;
  shm) PROFILE=shm; [[ $ONE_HOST -eq 1 ]] || { echo "netns_e1.sh: --transport shm needs --one-host" >&2; exit 2; } ;;
  *) echo "netns_e1.sh: --transport udp|shm, not $TRANSPORT" >&2; exit 2 ;;
esac
if ! command -v ip >/dev/null || ! command -v tc >/dev/null; then
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq iproute2
fi

TAG="vs$$"
NA="${TAG}a" NB="${TAG}b"
OUT="${OUT:-$(mktemp -d /tmp/vs_netns_XXXX)}"
mkdir -p "$OUT/logs"
DOMAIN=$(( 20 + $$ % 200 ))
PIDS=()

cleanup() {
  for p in "${PIDS[@]:-}"; do [[ -n "$p" ]] && kill -INT "$p" 2>/dev/null || true; done
  sleep 2
  for p in "${PIDS[@]:-}"; do [[ -n "$p" ]] && kill -KILL "$p" 2>/dev/null || true; done
  ip netns del "$NA" 2>/dev/null || true
  ip netns del "$NB" 2>/dev/null || true
  [[ $KEEP -eq 1 ]] || true
}
trap cleanup EXIT

# --- the two hosts and the link ------------------------------------------------------------------------
ip netns add "$NA"
ip netns add "$NB"
ip link add "${TAG}va" type veth peer name "${TAG}vb"
ip link set "${TAG}va" netns "$NA"
ip link set "${TAG}vb" netns "$NB"
ip -n "$NA" addr add 10.77.0.1/24 dev "${TAG}va"
ip -n "$NB" addr add 10.77.0.2/24 dev "${TAG}vb"
for ns in "$NA" "$NB"; do ip -n "$ns" link set lo up; done
ip -n "$NA" link set "${TAG}va" up
ip -n "$NB" link set "${TAG}vb" up
# multicast (SPDP discovery) goes over the link
ip -n "$NA" route add 224.0.0.0/4 dev "${TAG}va"
ip -n "$NB" route add 224.0.0.0/4 dev "${TAG}vb"
if [[ "$DELAY" != 0 ]]; then
  if ! ip netns exec "$NA" tc qdisc add dev "${TAG}va" root netem delay "${DELAY}ms"; then
    echo "netns_e1.sh: tc netem is not available in this kernel ($(uname -r): no sch_netem); cannot emulate" \
         "${DELAY} ms delay" >&2
    exit 3
  fi
  ip netns exec "$NB" tc qdisc add dev "${TAG}vb" root netem delay "${DELAY}ms"
fi
if [[ "$LOSS" != 0 ]]; then
  command -v nft >/dev/null || { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq nftables; }
  # numgen random mod 10000 < LOSS*100: each packet leaving the namespace dropped with probability LOSS %
  thr=$(python3 -c "print(int(round(float('$LOSS') * 100)))")
  for ns in "$NA" "$NB"; do
    ip netns exec "$ns" nft add table inet vsloss
    ip netns exec "$ns" nft add chain inet vsloss out '{ type filter hook output priority 0; policy accept; }'
    ip netns exec "$ns" nft add rule inet vsloss out oifname != "lo" numgen random mod 10000 lt "$thr" counter drop
  done
fi
if [[ "$RATE" != 0 ]]; then
  ip netns exec "$NA" tc qdisc add dev "${TAG}va" root tbf rate "${RATE}kbit" burst 256kb latency 400ms
  ip netns exec "$NB" tc qdisc add dev "${TAG}vb" root tbf rate "${RATE}kbit" burst 256kb latency 400ms
fi
for k in rmem_max wmem_max; do
  v=$(sysctl -n net.core.$k)
  [[ $v -ge 4194304 ]] || echo "[netns] warning: net.core.$k = $v < 4194304: the UDP profile's 4 MB socket buffers" \
    "are capped (sysctl -w net.core.$k=4194304)" >&2
done
ip -n "$NA" link show "${TAG}va" | grep -q "state UP\|LOWERLAYERDOWN\|UNKNOWN" || true

# --- parameters (from the scenario, as vs-run writes them) ---------------------------------------------
"$PY" - "$OUT" "$DURATION" <<'EOF'
import json, sys
from pathlib import Path
import yaml
from vs_bringup import scenario as sc
from vs_bringup.graph import _rcl_params
out, duration = Path(sys.argv[1]), float(sys.argv[2])
s = sc.load("e1_step", sets=[f"duration={duration}"])
for name in s["nodes"]:
    p = sc.node_params(s, name)
    if s["nodes"][name]["executable"] == "vs-sim":
        p["duration"] = duration
        p["startup_timeout"] = 120.0
    (out / f"{name}.params.yaml").write_text(yaml.safe_dump({"/**": {"ros__parameters": _rcl_params(p)}}))
meta = {"scenario": "e1_step", "netns": "true", "command": " ".join(sys.argv)}
rec = {"output": str(out / "run.mcap"), "topics": [""], "images": "off", "image_every_n": 10,
       "flush_interval": 1.0, "metadata_json": json.dumps(meta)}
(out / "recorder.params.yaml").write_text(yaml.safe_dump({"/**": {"ros__parameters": rec}}))
EOF

common_env=(env -u FASTRTPS_DEFAULT_PROFILES_FILE -u ROS_LOCALHOST_ONLY VS_FASTDDS_PROFILE="$PROFILE"
            ROS_DOMAIN_ID="$DOMAIN" ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET HOME="${HOME:-/root}"
            ROS_LOG_DIR="$OUT/logs/ros" PYTHONUNBUFFERED=1)
start() {  # start NS PEER NAME EXE
  local ns=$1 peer=$2 name=$3 exe=$4
  ip netns exec "$ns" "${common_env[@]}" ROS_STATIC_PEERS="$peer" \
    "$VENV/bin/$exe" --ros-args --params-file "$OUT/$name.params.yaml" >"$OUT/logs/$name.log" 2>&1 &
  PIDS+=($!)
  echo "[netns] $name ($exe) on $ns, pid $!"
}
# host B's nodes, or with --one-host the same nodes on host A (their static peer: host A itself)
HB=("$NB" 10.77.0.1)
[[ $ONE_HOST -eq 1 ]] && HB=("$NA" 10.77.0.1)
T0=$(date +%s.%N)
start "${HB[@]}" recorder vs-record
start "${HB[@]}" recognition vs-recognition
start "${HB[@]}" servo vs-servo
start "$NA" "$([[ $ONE_HOST -eq 1 ]] && echo 10.77.0.1 || echo 10.77.0.2)" sim vs-sim
SIM_PID=${PIDS[3]}
LIMIT=$(( 600 + ${DURATION%.*} * 30 ))
waited=0
while kill -0 "$SIM_PID" 2>/dev/null; do
  sleep 1; waited=$((waited + 1))
  for p in "${PIDS[@]:0:3}"; do kill -0 "$p" 2>/dev/null || { echo "[netns] a node on B died, see $OUT/logs" >&2; exit 1; }; done
  [[ $waited -lt $LIMIT ]] || { echo "[netns] the run did not finish within $LIMIT s" >&2; exit 1; }
done
T1=$(date +%s.%N)
for p in "${PIDS[@]:1:2}"; do kill -INT "$p" 2>/dev/null || true; done
sleep 2
kill -INT "${PIDS[0]}" 2>/dev/null || true
for p in "${PIDS[@]:0:3}"; do for _ in $(seq 40); do kill -0 "$p" 2>/dev/null || break; sleep 0.5; done; done
PIDS=()
grep -h "missed commands" "$OUT/logs/sim.log" | tail -1 || true
DROPPED=""
if [[ "$LOSS" != 0 ]]; then
  DROPPED=$(for ns in "$NA" "$NB"; do ip netns exec "$ns" nft list table inet vsloss | grep -o "packets [0-9]*" | awk '{s+=$2} END {print s}'; done | paste -sd+ | bc)
fi

"$PY" - "$OUT" "$DELAY" "$LOSS" "$RATE" "$T0" "$T1" "$JSON" "${DROPPED:-0}" "$ONE_HOST" "$PROFILE" <<'EOF'
import json, re, sys
from pathlib import Path
from vs_analysis.report import analyze_to
out, delay, loss, rate = Path(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
t0, t1, json_path, dropped = float(sys.argv[5]), float(sys.argv[6]), sys.argv[7], int(sys.argv[8] or 0)
one_host, profile = sys.argv[9] == "1", sys.argv[10]
fig = analyze_to(out / "run.mcap", out / "analysis")
st = fig.get("settling", {})
sim_log = (out / "logs" / "sim.log").read_text()
summ = re.findall(r"sim ([\d.]+) s in [\d.]+ s wall .*?(\d+) frames, missed commands (\d+)", sim_log)
frames, missed = (int(summ[-1][1]), int(summ[-1][2])) if summ else (None, None)
res = {"hosts": 1 if one_host else 2, "fastdds_profile": profile, "delay_ms": delay, "loss_pct": loss,
       "rate_kbit": rate, "wall_s": round(t1 - t0, 1), "settling": st,
       "final": fig["hand_error"]["final"], "servo_states": fig.get("servo_states"), "frames": frames,
       "missed_commands": missed, "packets_dropped_by_nft": dropped, "timing": fig.get("timing"),
       "recording": fig.get("recording"), "out": str(out)}
print("NETNS_RESULT " + json.dumps(res, default=str))
if json_path:
    from vs_interfaces.provenance import write_result
    write_result(json_path, res, command=["scripts/netns_e1.sh", *sys.argv[2:5]])
EOF
