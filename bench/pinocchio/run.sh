#!/usr/bin/env bash
# Pinocchio C++ anchor for ftarm's dynamics timings (issue 14). See README.md here.
#
#   bench/pinocchio/run.sh [VENV] [ROUNDS]
#
# VENV: a Python venv with `pip install pin cmeel-eigen` (the argument, else $PIN_VENV; no
# default path). Builds pin_bench.cpp header-only against the venv's cmeel prefix with
# -O3 -march=native, exports ftarm's models (cargo example export_chains), runs the program on
# each and prints a JSON array of per-call medians (aba_ns, rnea_ns, crba_ns) on stdout.
# Build products go to target/pinocchio/. Timings mean something only on an idle machine.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
venv="${1:-${PIN_VENV:-}}"
rounds="${2:-2000}"
py="$venv/bin/python"
[[ -n "$venv" && -x "$py" ]] || { echo "error: no Python venv (give one: run.sh VENV, or set PIN_VENV; it needs pip install pin cmeel-eigen)" >&2; exit 2; }

# cmeel installs C++ packages under site-packages/cmeel.prefix.
prefix="$("$py" -c 'import cmeel, os; print(os.path.join(os.path.dirname(os.path.dirname(cmeel.__file__)), "cmeel.prefix"))' 2>/dev/null || true)"
if [[ ! -d "$prefix/include/pinocchio" ]]; then
  prefix="$(ls -d "$venv"/lib/python3*/site-packages/cmeel.prefix 2>/dev/null | head -1)"
fi
[[ -d "$prefix/include/pinocchio" ]] || { echo "error: no Pinocchio headers under the venv's cmeel.prefix (pip install pin)" >&2; exit 2; }
[[ -d "$prefix/include/eigen3" ]] || { echo "error: no Eigen headers under $prefix/include/eigen3 (pip install cmeel-eigen)" >&2; exit 2; }
cxx="${CXX:-g++}"
command -v "$cxx" >/dev/null || { echo "error: no C++ compiler ($cxx)" >&2; exit 2; }

out="$root/target/pinocchio"
mkdir -p "$out/models"
# The boost.MPL limits are what Pinocchio's CMake config exports (its joint variant has more
# than 20 alternatives); without them boost::variant does not compile.
"$cxx" -std=c++17 -O3 -march=native -DNDEBUG \
  -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 \
  -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12 \
  -isystem "$prefix/include" -isystem "$prefix/include/eigen3" \
  "$here/pin_bench.cpp" -o "$out/pin_bench"

(cd "$root" && cargo run --quiet --release -p ftarm-dynamics --example export_chains -- "$out/models") >/dev/null

echo "["
first=1
for m in sirts5r ur5 panda random6 random7 random12 random24; do
  line="$("$out/pin_bench" "$out/models/$m.chain" "$rounds")"
  [[ $first -eq 1 ]] || echo ","
  first=0
  printf '  %s' "$line"
done
echo
echo "]"
