#!/usr/bin/env bash
# The main job on embedded defaults: installs what is needed, builds, and runs the Moon
# mission (config/moon.yaml: in-process links, a SQLite store, simulated time) from a fresh
# store. Writes out/moon-report.json and out/moon-report.html.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/install-deps.sh"
"$root/scripts/build.sh" --runtime
mkdir -p "$root/out"
cd "$root/out"
rhr="$root/build/bin/rhr"
# Every run starts from what the robot knows before the mission: objects, no skills.
rm -f moon-store.sqlite moon-store.sqlite-wal moon-store.sqlite-shm
"$rhr" store import --url sqlite:moon-store.sqlite --in "$root/config/moon-objects.yaml"
"$rhr" run "$root/config/moon.yaml" --report moon-report.json --report-html moon-report.html
# The mission's verdict: every subtask done.
python3 - moon-report.json <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
print(f"moon: {r['sim_time_s']:.1f} s of mission in {r['wall_time_s']:.1f} s of wall time "
      f"({r['sim_time_s'] / max(r['wall_time_s'], 1e-9):.1f}x real time)")
ok = True
for t in r["subtasks"]:
    took = f"{t['end_s'] - t['start_s']:.1f} s" if t["start_s"] is not None and t["end_s"] is not None else "-"
    print(f"  {t['name']}: {'done' if t['ok'] else 'NOT DONE'} ({took}){'' if t['ok'] else ': ' + t.get('why', '')}")
    ok = ok and t["ok"]
sys.exit(0 if ok and r["subtasks"] else 1)
PY
echo "report: $root/out/moon-report.html"
