#!/usr/bin/env bash
# Rebuild knowledge/learned/seed-1000.toml: what `analogy learn` makes of 72 generated training scenes
# (all nine families, 8 each, real masses; training seed 1000: never used for a reported test figure), solved with the
# taught examples only (knowledge/examples/*.toml); where the analogy fails an operation, the search
# sweep explores it (--explore). Run from anywhere; takes about 45 minutes on 2 idle cores.
#   bash knowledge/learned/reproduce.sh [ANALOGY]      (ANALOGY: the analogy command, default "analogy")
set -euo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
ANALOGY="${1:-analogy}"
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
cd "$WORK"   # relative paths: the scene paths stored in the examples do not depend on where this runs
for f in "$HERE"/../examples/*.toml; do "$ANALOGY" kb import "$f" --kb taught.db > /dev/null; done
# Real masses (the generator's default since issue 21) and the compliant cup: relearned 2026-12-22.
"$ANALOGY" generate all train --count 72 --seed 1000 --quiet > /dev/null
"$ANALOGY" learn train --kb learned.db --from taught.db --explore --workers 2 --quiet > learn.txt
tail -1 learn.txt
"$ANALOGY" kb export "$HERE/seed-1000.toml" --kb learned.db
