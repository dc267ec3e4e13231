#!/usr/bin/env bash
# Re-run every case of issue 10 at the user's level (docs/hardening.md records the results).
# usage: benchmarks/hardening_cases.sh [SCRATCH]   (assistlearn from .venv, or $ASSISTLEARN)
# Each line: case | exit status | seconds | stderr lines | the last stderr line (cut to 160 chars).
set -u
ROOT=$(cd "$(dirname "$0")/.." && pwd)
A=${ASSISTLEARN:-"$ROOT/.venv/bin/python -m assistlearn"}
PY=${PYTHON:-"$ROOT/.venv/bin/python"}
W=${1:-$(mktemp -d)}
mkdir -p "$W" && cd "$W" || exit 1
unset ASSISTLEARN_DEBUG ASSISTLEARN_PROGRESS ASSISTLEARN_DB
say() { printf '%s\n' "$*"; }
run() {  # run CASE CMD...: one line of what it did
  local name=$1; shift
  local t0=$(date +%s.%N)
  timeout 300 "$@" >"$W/out.txt" 2>"$W/err.txt" </dev/null
  local rc=$? t1=$(date +%s.%N)
  printf '%s | %s | %.1f | %s | %s\n' "$name" "$rc" "$(echo "$t1 - $t0" | bc)" "$(wc -l <"$W/err.txt")" \
    "$(tail -n 1 "$W/err.txt" | cut -c1-160)"
}
mode() { stat -c '%a %n' "$@" | tr '\n' ';'; echo; }

printf 'frame,joint,x,y,z\n' > one.csv
for j in torso left_shoulder left_elbow left_hand right_shoulder right_elbow right_hand; do echo "0,$j,0.1,0.2,2.0" >> one.csv; done
say "== 1 hot journal after kill -9 during an import; a busy database"
$A demos simulate big.jsonl --demonstrators 15 >/dev/null 2>&1
for delay in 1 2 3; do
  rm -f k.db k.db-journal k.db-wal
  $A repo import big.jsonl --db k.db >/dev/null 2>&1 & pid=$!
  for _ in $(seq 1 600); do [ -e k.db-journal ] && break; sleep 0.01; done; sleep 0.$delay
  kill -9 $pid 2>/dev/null; wait $pid 2>/dev/null
  say "kill after journal+0.$delay s: journal left: $([ -e k.db-journal ] && echo yes || echo no)"
  run "1 repo list after the kill" $A repo list --db k.db
  say "integrity_check: $(sqlite3 k.db 'PRAGMA integrity_check' 2>&1 | head -1)"
done
$A repo import big.jsonl --db busy.db >/dev/null 2>&1
$PY -c "import sqlite3,time; c=sqlite3.connect('busy.db'); c.execute('BEGIN EXCLUSIVE'); time.sleep(8)" & hold=$!
sleep 1
ASSISTLEARN_DB_TIMEOUT=2 run "1 repo import while another process writes" $A repo import big.jsonl --db busy.db
kill $hold 2>/dev/null; wait $hold 2>/dev/null

say "== 2 two assist sessions of user4 in one folder"
$A assist --user user4 --out w2 --max-turns 2 >/dev/null 2>&1   # the first builds the folder
n=$(ls w2/sessions | wc -l)  # the first waits at its prompt, holding its session
(sleep 120) | $A assist --user user4 --out w2 --interactive --max-turns 300 >/dev/null 2>&1 & first=$!
until [ "$(ls w2/sessions | wc -l)" -gt "$n" ]; do sleep 0.05; done
run "2 a second session of user4 while one runs" $A assist --user user4 --out w2 --max-turns 300 --seed 2
kill $first 2>/dev/null; wait $first 2>/dev/null
$A assist --user user4 --out w2 --max-turns 300 --seed 4 2>/dev/null | tail -n 1 | cut -c1-200
say "logs: $(ls w2/sessions | tr '\n' ' ')"
$PY - <<'PY'
import json, pathlib, sqlite3
logs = sorted(pathlib.Path("w2/sessions").glob("*.json"))
turns = sum(len(json.loads(p.read_text())["turns"]) for p in logs)
print(f"turns in the logs: {turns}")
PY
run "2 repo list of w2 (stored policy)" $A repo list --db w2/behaviors.db
rm -f "$(ls w2/sessions/*.json | head -1)"
$A assist --user user4 --out w2 --max-turns 2 --seed 3 >/dev/null 2>&1
say "after deleting the oldest log and one more session: $(ls w2/sessions | wc -l) logs, names unique: $(ls w2/sessions | sort | uniq -d | wc -l) duplicates"

say "== 3 study killed part-way; two at once; too big"
$A study --out s --episodes 40 --runs 1 >/dev/null 2>&1
before=$(cd s && find . -type f -not -path './.*' | sort | xargs sha256sum | sha256sum)
for after in 1 5 10; do
  $A study --out s --episodes 40 --runs 1 --seed 9 >/dev/null 2>&1 & pid=$!
  sleep $after; kill -9 $pid 2>/dev/null; wait $pid 2>/dev/null
  now=$(cd s && find . -type f -not -path './.*' | sort | xargs sha256sum | sha256sum)
  say "study killed after $after s: outputs $([ "$now" = "$before" ] && echo byte-identical || echo CHANGED); \
hidden leftovers: $(ls -a s | grep -c '^\.study-') (removed by the next run)"
done
$A study --out s --episodes 40 --runs 1 >/dev/null 2>&1 & pid=$!
sleep 8
run "3 a second study on the folder" $A study --out s --episodes 40 --runs 1
kill -9 $pid 2>/dev/null; wait $pid 2>/dev/null
run "3 study --episodes 1000000000" $A study --out big --episodes 1000000000
say "big/ created: $([ -e big ] && echo yes || echo no)"
for cmd in "personalize --episodes 1000000000" "compare-learners --runs 1000000000" \
           "demos simulate x.jsonl --demonstrators 1000000000" "users generate --kind global --n 1000000000000 --out pop" \
           "assist --user user1 --max-turns 1000000000" "ingest skeleton one.csv --out t.json --max-gap 100000000000000000000"; do
  run "3 $cmd" $A $cmd
done
$A personalize --users user1 --compliance 1 --episodes 20 --runs 1 --out p >/dev/null 2>&1
$A personalize --users user1,user2,user3,user4 --episodes 50000 --runs 20 --out p >/dev/null 2>&1 & pid=$!
for _ in $(seq 1 3000); do ls -a p | grep -q '^\.personalize-' && break; sleep 0.01; done
run "3 personalize while another writes p" $A personalize --users user1 --compliance 1 --episodes 20 --runs 1 --out p
run "3 compare-learners while personalize writes p" $A compare-learners --population user1 --compliance 1 --episodes 20 --runs 1 --learners paper --out p
kill -9 $pid 2>/dev/null; wait $pid 2>/dev/null
say "p after the kill: $(ls p | tr '\n' ' ') hidden: $(ls -a p | grep -c '^\.personalize-')"

say "== 4 unbounded input"
mkdir -p sess && printf 'demonstrator: d1\nbehavior: instruct_next_step\nstep: fill_kettle\nfunctioning: focused\nactivity: completed\n' > sess/scenario.yaml
printf '0.2 1.8 Can you fill the kettle?\n' > sess/transcript.txt
ln -sf /dev/zero sess/audio.wav; mkfifo sess/skeleton.csv 2>/dev/null
run "4 ingest audio of a link to /dev/zero" $A ingest audio sess/audio.wav
run "4 ingest skeleton of a FIFO" $A ingest skeleton sess/skeleton.csv
ln -sf /dev/urandom urandom.csv
run "4 ingest skeleton of a link to /dev/urandom" $A ingest skeleton urandom.csv
run "4 ingest session with /dev/zero audio and FIFO skeleton" $A ingest session sess --db sess.db
$PY - <<'PY'
bomb = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{c}: &{c} [{', '.join([f'*{p}'] * 9)}]\n" for p, c in zip("abcdefgh", "bcdefghi"))
open("bomb.yaml", "w").write(bomb)
import io, zipfile
data = io.BytesIO()
with zipfile.ZipFile(data, "w", zipfile.ZIP_DEFLATED) as z:
    z.writestr("schema.json", b"{" + b" " * (600 * 2**20) + b"}")
open("bomb.skops", "wb").write(data.getvalue())
PY
run "4 optimum --user alias bomb" $A optimum --user bomb.yaml
run "4 optimum --activity alias bomb" $A optimum --activity bomb.yaml
say "bomb.skops: $(stat -c %s bomb.skops) bytes, 600 MB unpacked"
run "4 explain a skops that unpacks to 600 MB (limit 512 MB)" $A explain bomb.skops
sed "s/^compliance: .*/compliance: $(printf 'x%.0s' $(seq 1 2000))/" "$ROOT/src/assistlearn/users/profiles/user1.yaml" > huge.yaml
run "4 a 2000-character bad value" $A optimum --user huge.yaml

say "== 5 values that are not numbers"
for f in compliance noise persistence; do
  grep -v "^$f:" "$ROOT/src/assistlearn/users/profiles/user4.yaml" > nan-$f.yaml; echo "$f: .nan" >> nan-$f.yaml
  run "5 optimum, profile $f: .nan" $A optimum --user nan-$f.yaml
done
run "5 assist, profile compliance: .nan" $A assist --user nan-compliance.yaml --out w5 --max-turns 2
for cmd in "study --out o5" "personalize --out o5" ; do
  for opt in "--lam inf" "--alpha-power 1e308" "--seed -1" "--lam nan"; do run "5 $cmd $opt" $A $cmd $opt; done
done
for cmd in "compare-learners --out o5" "demos simulate o5.jsonl" "users generate --kind global --out o5" "assist --user user1 --out o5"; do
  run "5 $cmd --seed -1" $A $cmd --seed -1
done
for cmd in "personalize --out o5" "compare-learners --out o5" "optimum"; do
  run "5 $cmd --compliance 0" $A $cmd --compliance 0
  run "5 $cmd --compliance inf" $A $cmd --compliance inf
done
say "o5 created: $([ -e o5 ] && echo yes || echo no)"

say "== 6 names from files become paths"
sed 's/^name: .*/name: "..\/..\/ESCAPED"/' "$ROOT/src/assistlearn/users/profiles/user4.yaml" > esc.yaml
mkdir -p deep/a/b && (cd deep/a/b && run "6 assist --robot sim, profile name ../../ESCAPED" $A assist --user ../../../esc.yaml --robot sim --out w6 --max-turns 2)
say "written outside deep/a/b: $(find deep -maxdepth 2 -newer esc.yaml -not -path 'deep/a/b*' -not -name a -not -name deep | wc -l) files; ESCAPED anywhere: $(find . -name '*ESCAPED*' | wc -l)"
mkdir -p s6 && cp sess/scenario.yaml s6/ && printf 'id: ../../x\n' >> s6/scenario.yaml && cp sess/transcript.txt s6/
$PY -c "
import csv
w = csv.writer(open('s6/skeleton.csv', 'w', newline=''))
w.writerow(['frame', 'joint', 'x', 'y', 'z'])
for f in range(45):
    for j, p in {'torso': (0, 0, 2), 'left_shoulder': (.2, .3, 2), 'left_elbow': (.2, 0, 2), 'left_hand': (.2, -.3, 2),
                 'right_shoulder': (-.2, .3, 2), 'right_elbow': (-.2, 0, 2), 'right_hand': (-.2, -.3, 2)}.items():
        w.writerow([f, j, *p])
"
run "6 ingest session with id ../../x" $A ingest session s6 --db s6.db

say "== 7 file contents in errors"
mkdir -p s7 && cp s6/transcript.txt s6/skeleton.csv s7/ && ln -sf /etc/passwd s7/scenario.yaml
run "7 ingest session, scenario.yaml -> /etc/passwd" $A ingest session s7 --db s7.db
say "error echoes 'root:': $(grep -c 'root:' "$W/err.txt")"

say "== 8 health data at rest, paths in results"
(umask 000; $A repo import big.jsonl --db m8/b.db >/dev/null 2>&1; $A repo export m8/x/e.jsonl --db m8/b.db >/dev/null 2>&1
 $A assist --user user4 --robot sim --out m8/w --max-turns 2 >/dev/null 2>&1)
say "umask 000: $(mode m8 m8/b.db m8/x m8/x/e.jsonl m8/w m8/w/behaviors.db m8/w/sessions $(ls -d m8/w/sessions/* m8/w/*.gif m8/w/models/* 2>/dev/null | head -4))"
say "study outputs: $(cd s && stat -c '%a' $(find . -not -path './.*') | sort | uniq -c | tr '\n' ' ')"
$A study --out "$W/abs-study" --episodes 20 --runs 1 --demos "$W/big.jsonl" >/dev/null 2>&1
say "absolute '$W' in results.json/report.html: $(grep -c "$W" abs-study/results.json abs-study/report.html | tr '\n' ' ')"
$A personalize --users "$ROOT/src/assistlearn/users/profiles/user1.yaml" --compliance 1 --episodes 20 --runs 1 --out "$W/abs-p" >/dev/null 2>&1
cp "$ROOT/src/assistlearn/users/profiles/user2.yaml" u2.yaml
$A compare-learners --population "$W/u2.yaml,user1" --compliance 1 --episodes 20 --runs 1 --learners paper --out "$W/abs-c" >/dev/null 2>&1
say "absolute paths in personalize/compare outputs: $(grep -c "$W\|$ROOT" abs-p/results.json abs-c/compare.json abs-c/compare.html | tr '\n' ' ')"
say "users recorded: $(grep -o '"users": \[[^]]*' abs-p/results.json | tr -d '\n ') / $(grep -A3 '"users"' abs-c/compare.json | tr -d '\n ' | cut -c1-120)"

say "== smaller"
run "s one-frame skeleton CSV" $A ingest skeleton one.csv
$PY -c "
import csv
w = csv.writer(open('far.csv', 'w', newline=''))
w.writerow(['frame', 'joint', 'x', 'y', 'z'])
for f in range(45):
    for j in ['torso', 'left_shoulder', 'left_elbow', 'left_hand', 'right_shoulder', 'right_elbow', 'right_hand']:
        w.writerow([f, j, 1e308 if j == 'right_hand' else 0.1, 0.2, 2.0])
"
run "s 1e308 coordinates" $A ingest skeleton far.csv
$PY - <<'PY'
import json
rec = next(r for r in map(json.loads, open("big.jsonl")) if r.get("utterances"))
rec["utterances"][0]["text"] = "hello \x1b[2J\x1b[31mRED"
open("ansi.jsonl", "w").write(json.dumps(rec) + "\n")
open("ansi.id", "w").write(rec["id"])
open("sur.jsonl", "w").write(json.dumps(rec).replace("hello \\u001b[2J\\u001b[31mRED", "lone \\ud800 here") + "\n")
PY
$A repo import ansi.jsonl --db ansi.db >/dev/null 2>&1
run "s replay of an utterance with ANSI escapes" $A replay "$(cat ansi.id)" --db ansi.db
say "raw ESC bytes on stdout: $(grep -c $'\x1b' "$W/out.txt"), escaped shown: $(grep -c '\\x1b' "$W/out.txt")"
run "s repo import of a lone surrogate" $A repo import sur.jsonl --db sur.db
say "sur.db exists: $([ -e sur.db ] && echo yes || echo no)"
say "scratch: $W"
