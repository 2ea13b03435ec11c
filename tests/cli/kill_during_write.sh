#!/usr/bin/env bash
# `kill -9` while `armkit plan` runs, at spread-out moments, again and again on one output file:
# after each kill the file is either the previous one, byte for byte, or a complete new plan
# (issue 30). Usage: kill_during_write.sh ARMKIT SCENARIO WORKDIR [TRIES]
set -u
armkit=$1 scenario=$2 dir=$3 tries=${4:-12}
mkdir -p "$dir"
out=$dir/killed.plan.json
"$armkit" plan "$scenario" -o "$out" --seed 1 >/dev/null || { echo "the first plan failed"; exit 1; }
cp "$out" "$dir/previous.json"
start=$(date +%s%N)
"$armkit" plan "$scenario" -o "$dir/timed.plan.json" --seed 2 >/dev/null
ms=$(( ($(date +%s%N) - start) / 1000000 ))  # how long one run takes here
replaced=0 kept=0
for i in $(seq 1 "$tries"); do
  "$armkit" plan "$scenario" -o "$out" --seed $((i + 2)) >/dev/null 2>&1 &
  pid=$!
  # spread the kills over the whole run, the write at its end included
  sleep "$(awk -v i="$i" -v n="$tries" -v ms="$ms" 'BEGIN { printf "%.3f", (i - 0.5) / n * ms * 1.1 / 1000 }')"
  kill -9 "$pid" 2>/dev/null
  wait "$pid" 2>/dev/null
  if cmp -s "$out" "$dir/previous.json"; then
    kept=$((kept + 1))
  elif python3 -c 'import json, sys; d = json.load(open(sys.argv[1])); sys.exit(0 if "segments" in d else 1)' "$out"; then
    replaced=$((replaced + 1))
    cp "$out" "$dir/previous.json"
  else
    echo "try $i: the output is neither the previous plan nor a complete new one"
    exit 1
  fi
done
echo "$tries kills: previous file kept $kept times, complete new plan $replaced times"
