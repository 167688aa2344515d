#!/usr/bin/env bash
# The renderer's figures (bench_render: output sensitivity, full-resolution ratio,
# primitive rate, cold fly-in) on the device tool's GPU machine, in one call. From
# the repository root there, after scripts/device-pack here:
#   run(command="tests/bench/device-bench.sh", carry=[".device"], timeout_s=560)
# Per class, in order, while time is left (BUDGET_S, 520 s by default): fv-gen and
# fv-build of the 10M and 1M models, then bench_render on them. Writes to $OUT:
# device-bench.log, and CLASS.json / CLASS.txt per class benched. LOCAL=1 runs it
# here (llvmpipe, no packages unpacked), with N10 / N1 / CLASSES to make it small.
set -uo pipefail
OUT=${OUT:-/tmp/device-bench-out}
mkdir -p "$OUT"
D=.device
start=$(date +%s)
left() { echo $(( ${BUDGET_S:-520} - ($(date +%s) - start) )); }
# A step's limit, keeping `keep` seconds for what follows; 0 when none is left
# (GNU timeout would read 0 as no limit at all).
limit() { local t=$(( $(left) - $1 )); (( t >= 10 )) && echo "$t" || echo 0; }
log() { echo "[$(date +%T) +$(( $(date +%s) - start ))s] $*" | tee -a "$OUT/device-bench.log"; }
[[ -x $D/bin/bench_render && -f $D/lib.tar.xz ]] || { log "no .device/: run scripts/device-pack first and carry .device"; exit 1; }

if [[ ${LOCAL:-0} != 1 ]]; then
  # glvnd's loaders; the NVIDIA driver's EGL vendor file where this image keeps it.
  for f in "$D"/gl/*.deb; do dpkg -x "$f" /; done
  ldconfig
  vendor=/usr/local/nvidia/share/glvnd/egl_vendor.d/10_nvidia.json
  [[ -f $vendor ]] && export __EGL_VENDOR_LIBRARY_FILENAMES=$vendor
  nvidia-smi -L 2>&1 | tee -a "$OUT/device-bench.log"
fi
lib=/tmp/fvdev-lib
mkdir -p "$lib"
python3 -c "import sys, tarfile; tarfile.open(sys.argv[1]).extractall(sys.argv[2])" "$D/lib.tar.xz" "$lib" || { log "cannot unpack the libraries"; exit 1; }
export LD_LIBRARY_PATH=$lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}
export FARVOXELS_GL=egl
B=$D/bin
W=/tmp/fvdev
mkdir -p "$W"
N10=${N10:-10000000}
N1=${N1:-1000000}
log "cores $(nproc); sizes $N10 / $N1; classes ${CLASSES:-scan assembly isosurface}"

# The GL first: a small forest drawn headless says which GL the figures come from.
$B/fv-gen scan --triangles 20000 --seed 1 -o "$W/probe.ply" -q && $B/fv-build "$W/probe.ply" -o "$W/probe.fvf" -q &&
  timeout 60 $B/farvoxels --headless "$W/probe.fvf" --camera-path orbit --max-frames 3 --out "$W/probe" -q
log "GL: $(python3 -c "import json; print(json.load(open('$W/probe/summary.json'))['gl'])" 2>&1)"

for K in ${CLASSES:-scan assembly isosurface}; do
  if (( $(left) < 150 )); then log "$K: skipped, $(left) s left"; continue; fi
  ok=1
  for N in "$N10" "$N1"; do
    [[ -d $W/$K-$N.fvf ]] && continue
    t=$(limit 60); (( t > 0 )) && timeout "$t" $B/fv-gen "$K" --triangles "$N" --seed 1 -o "$W/$K-$N.ply" -q &&
      t=$(limit 60) && (( t > 0 )) && timeout "$t" $B/fv-build "$W/$K-$N.ply" -o "$W/$K-$N.fvf" -q || { ok=0; break; }
    rm -f "$W/$K-$N.ply"
    log "$K $N: forest built"
  done
  (( ok )) || { log "$K: no forests in time"; continue; }
  t=$(limit 5); (( t > 0 )) || { log "$K: no time left for bench_render"; continue; }
  timeout "$t" $B/bench_render --forest "$W/$K-$N10.fvf" --small "$W/$K-$N1.fvf" \
    --flyin "assets/paths/$K-flyin.json" --distances 1,2.5 --fps 3 --fullres-views 3 \
    --out "$W/br-$K" --json "$OUT/$K.json" > "$OUT/$K.txt" 2>&1
  log "$K: bench_render exit $?"
done
log "done"
