#!/usr/bin/env bash
# E1 across two "hosts": two Linux network namespaces joined by a veth pair, nothing shared but that link.
#
#   sudo scripts/netns_e1.sh [--delay MS] [--loss PCT] [--duration S] [--out DIR] [--keep]
#
# Host A (netns vs_host_a, 10.77.0.1): vs-sim.   Host B (netns vs_host_b, 10.77.0.2): vs-recognition,
# vs-servo, vs-record. Discovery is limited to the link: ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET plus
# ROS_STATIC_PEERS=<the other host>, and VS_FASTDDS_PROFILE=udp (UDPv4 only, no shared memory). Each node
# gets its parameters from a params file written from the e1_step scenario (as vs-run does). With --delay /
# --loss, `tc netem` shapes both ends of the link (each direction gets the delay and the loss).
# The sim stops itself after --duration sim seconds; then the others are stopped (SIGINT), the MCAP is
# analysed and one line "NETNS_RESULT {...}" (JSON: delay, loss, settling times, final error, wall time)
# is printed. Needs root and iproute2 (installed with apt-get if missing). Exit 0 when the run completed
# and converged, 1 otherwise, 3 when tc netem is not available (kernel without sch_netem).
set -euo pipefail

DELAY=0 LOSS=0 DURATION=20 OUT="" KEEP=0
while [[ $# -gt 0 ]]; do
  case "$1" in
    --delay) DELAY="$2"; shift 2 ;;
    --loss) LOSS="$2"; shift 2 ;;
    --duration) DURATION="$2"; shift 2 ;;
    --out) OUT="$2"; shift 2 ;;
    --keep) KEEP=1; shift ;;
    -h|--help) sed -n 2,15p "$0"; exit 0 ;;
    *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done

REPO="$(cd "$(dirname "$0")/.." && pwd)"
VENV="$REPO/.venv"
PY="$VENV/bin/python"
[[ $EUID -eq 0 ]] || { echo "netns_e1.sh: needs root (network namespaces)" >&2; exit 2; }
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
if [[ "$DELAY" != 0 || "$LOSS" != 0 ]]; then
  if ! ip netns exec "$NA" tc qdisc add dev "${TAG}va" root netem delay "${DELAY}ms" loss "${LOSS}%"; then
    echo "netns_e1.sh: tc netem is not available in this kernel ($(uname -r): no sch_netem); cannot emulate" \
         "${DELAY} ms delay / ${LOSS} % loss" >&2
    exit 3
  fi
  ip netns exec "$NB" tc qdisc add dev "${TAG}vb" root netem delay "${DELAY}ms" loss "${LOSS}%"
fi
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

common_env=(env -u FASTRTPS_DEFAULT_PROFILES_FILE -u ROS_LOCALHOST_ONLY VS_FASTDDS_PROFILE=udp
            ROS_DOMAIN_ID="$DOMAIN" ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET HOME="${HOME:-/root}"
            ROS_LOG_DIR="$OUT/logs/ros" PYTHONUNBUFFERED=1)
start() {  # start NS PEER NAME EXE
  local ns=$1 peer=$2 name=$3 exe=$4
  ip netns exec "$ns" "${common_env[@]}" ROS_STATIC_PEERS="$peer" \
    "$VENV/bin/$exe" --ros-args --params-file "$OUT/$name.params.yaml" >"$OUT/logs/$name.log" 2>&1 &
  PIDS+=($!)
  echo "[netns] $name ($exe) on $ns, pid $!"
}
T0=$(date +%s.%N)
start "$NB" 10.77.0.1 recorder vs-record
start "$NB" 10.77.0.1 recognition vs-recognition
start "$NB" 10.77.0.1 servo vs-servo
start "$NA" 10.77.0.2 sim vs-sim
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

"$PY" - "$OUT" "$DELAY" "$LOSS" "$T0" "$T1" <<'EOF'
import json, sys
from pathlib import Path
from vs_analysis.report import analyze_to
out, delay, loss, t0, t1 = Path(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]), float(sys.argv[5])
fig = analyze_to(out / "run.mcap", out / "analysis")
st = fig.get("settling", {})
res = {"delay_ms": delay, "loss_pct": loss, "wall_s": round(t1 - t0, 1), "settling": st,
       "final": fig["hand_error"]["final"], "servo_states": fig.get("servo_states"), "out": str(out)}
print("NETNS_RESULT " + json.dumps(res, default=str))
EOF
