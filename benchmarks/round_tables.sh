#!/usr/bin/env bash
# A round's tables of docs/results.md, made once on the test seeds (docs/evaluation.md, "Seeds").
#   bash benchmarks/round_tables.sh OUT_DIR [SEED1 SEED2 SEED3]   # from a checkout with .venv; 23-32 min on 2 cores
# SEED1: the generated-scenes table (all families, 108 scenes); SEED2: the six box families x 10; SEED3: their
# turns and scans. Default 9501 9502 9503, the test seeds named for the round after 9401-9403.
# Writes the scenes, every eval's JSON and text, and times.txt (wall and CPU seconds per run) into OUT_DIR.
set -u
OUT=$1
S1=${2:-9501}; S2=${3:-9502}; S3=${4:-9503}
cd "$(dirname "$0")/.."
A=".venv/bin/python run.py"
T="/usr/bin/time -f %e_s_wall_%U_s_user -a -o $OUT/times.txt"
mkdir -p "$OUT"
git rev-parse HEAD > "$OUT/commit.txt"
# --settle (from the round of 9201 on): a scene pybullet cannot bring to rest is drawn again, not an error row
$A generate all --count 108 --seed "$S1" "$OUT/t$S1" --settle --quiet
for f in books-shelf boxes-stack box-corner freezer-stack cans-shelf bread-bin; do
  $A generate $f --count 10 --seed "$S2" "$OUT/axis" --settle --quiet
done
.venv/bin/python benchmarks/make_turned_and_clouds.py "$OUT/axis" "$OUT/turned" "$OUT/cloud" --seed "$S3" > "$OUT/make.txt" 2>&1
run() {  # run NAME ARGS...: one eval, its JSON, text and time
  local name=$1; shift
  echo "$name" >> "$OUT/times.txt"
  $T $A eval "$@" --workers 2 --json-file "$OUT/$name.json" --quiet > "$OUT/$name.txt" 2> "$OUT/$name.err"
}
run oracle "$OUT/t$S1" --oracle --until-feasible
run kb "$OUT/t$S1" --verify --baseline fixed,random
run lfo "$OUT/t$S1" --verify --leave-family-out
.venv/bin/python benchmarks/feasible_table.py --oracle "$OUT/oracle.json" shipped="$OUT/kb.json" \
  leave-family-out="$OUT/lfo.json" --check-impossible > "$OUT/feasible.md"
run real scenes/real --verify --baseline fixed,random
S="books-shelf-2 boxes-shelf boxes-shelf-2 box-corner box-corner-2 box-corner-3 bread bread-2 cans-shelf cans-shelf-2 pizza-boxes-freezer pizza-boxes-freezer-2"
TS=$(for s in $S; do echo scenes/$s.toml; done)
run loo $TS --leave-one-out --verify --baseline fixed,random,search
run single $TS --single books-shelf --verify
for s in axis turned cloud; do run $s "$OUT/$s" --verify --baseline fixed,random; done
