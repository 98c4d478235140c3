#!/usr/bin/env bash
# ftarm's release binary against Pinocchio's C++ aba, side by side, in one run (issue 26).
#
#   bench/pinocchio/compare.sh [VENV] [ROUNDS]
#
# VENV as for run.sh (argument, else $PIN_VENV). Runs run.sh (Pinocchio's aba/rnea/crba on
# ftarm's exported models), then `target/release/xtask bench --robot F --json` on the same
# models (the release profile, what `cargo xtask bench` runs), and prints one JSON array with,
# per model, both sides' figures and the ratio state_derivative / Pinocchio aba. The models:
# the paper's 5R (fixtures/sirts.json), the UR5 and the Panda with assumed motors
# (fixtures/robots/*_assumed_motors.json: the same URDF chains Pinocchio gets, plus motors,
# which its aba has no model of) and the scaling bench's random chains n = 6, 7, 12, 24
# (written by the export_chains example as robot files beside the chain files).
# Timings mean something only on an idle machine; each side's medians are in the output.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
venv="${1:-${PIN_VENV:-}}"
rounds="${2:-2000}"
[[ -n "$venv" && -x "$venv/bin/python" ]] || {
  echo "error: no Python venv (give one: compare.sh VENV, or set PIN_VENV; it needs pip install pin cmeel-eigen)" >&2
  exit 2
}
out="$root/target/pinocchio"
pin="$("$here/run.sh" "$venv" "$rounds")"
(cd "$root" && cargo build --quiet --release -p xtask)
xtask="$root/target/release/xtask"
robots=(
  "sirts5r=$root/fixtures/sirts.json"
  "ur5=$root/fixtures/robots/ur5_assumed_motors.json"
  "panda=$root/fixtures/robots/panda_assumed_motors.json"
  "random6=$out/models/random6.json"
  "random7=$out/models/random7.json"
  "random12=$out/models/random12.json"
  "random24=$out/models/random24.json"
)
ours="["
for r in "${robots[@]}"; do
  name="${r%%=*}"
  file="${r#*=}"
  line="$("$xtask" bench --robot "$file" --json)"
  [[ "$ours" == "[" ]] || ours+=","
  ours+="{\"model\": \"$name\", \"ftarm\": $line}"
done
ours+="]"
PIN="$pin" OURS="$ours" "$venv/bin/python" - <<'EOF'
import json, os
pin = {p["model"]: p for p in json.loads(os.environ["PIN"])}
rows = []
for o in json.loads(os.environ["OURS"]):
    f, p = o["ftarm"], pin[o["model"]]
    assert f["dof"] == p["n"], (o["model"], f["dof"], p["n"])
    rows.append({
        "model": o["model"], "n": p["n"], "ftarm_path": f["path"],
        "ftarm_forward_algorithm": f["forward_algorithm"], "ftarm_profile": f["profile"],
        "ftarm_state_derivative_ns": f.get("state_derivative_ns"),
        "ftarm_forward_dynamics_ns": f["forward_dynamics_ns"], "ftarm_aba_ns": f["aba_ns"],
        "pinocchio_aba_ns": p["aba_ns"], "pinocchio_rnea_ns": p["rnea_ns"],
        "pinocchio_crba_ns": p["crba_ns"],
        "ratio_state_derivative_to_pinocchio_aba":
            None if f.get("state_derivative_ns") is None
            else round(f["state_derivative_ns"] / p["aba_ns"], 3),
        "ratio_aba_to_pinocchio_aba": round(f["aba_ns"] / p["aba_ns"], 3),
    })
print(json.dumps(rows, indent=1))
EOF
