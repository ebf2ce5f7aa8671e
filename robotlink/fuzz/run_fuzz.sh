#!/usr/bin/env bash
# robotlink/fuzz/run_fuzz.sh — builds each protocol decoder's libFuzzer target with clang++
# (-fsanitize=fuzzer,address,undefined) and runs it for RUNS inputs from a seed corpus of the
# shared test vectors. CTest runs it as `fuzz_robotlink_decoders`; by hand:
#   robotlink/fuzz/run_fuzz.sh clang++ . build/fuzz 1000000
# Needs clang and libclang-rt-14-dev (scripts/install-deps.sh). Exits non-zero on any crash.
set -euo pipefail
CXX=${1:?clang++ path}; SRC=${2:?source dir}; OUT=${3:?work dir}; RUNS=${4:-1000000}
SRC=$(cd "$SRC" && pwd)
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
FLAGS=(-std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
       -I"$SRC/robotlink/include" -I"$SRC/core/include" -I/usr/include/eigen3 -I"$OUT/gen")

mkdir -p "$OUT/gen"
if [ ! -e "$OUT/gen/egm/proto/egm.pb.cc" ] || [ "$SRC/robotlink/egm/proto/egm.proto" -nt "$OUT/gen/egm/proto/egm.pb.cc" ]; then
  protoc --proto_path="$SRC/robotlink" --cpp_out="$OUT/gen" "$SRC/robotlink/egm/proto/egm.proto"
fi

newer() {  # target sources...: true if target is missing or older than a source
  local t=$1; shift
  [ ! -e "$t" ] || [ -n "$(find "$@" -newer "$t" 2>/dev/null | head -1)" ]
}
obj() {  # name source: one object, compiled once
  if newer "$OUT/$1.o" "$2"; then echo "fuzz: compiling $1"; "$CXX" "${FLAGS[@]}" -c "$2" -o "$OUT/$1.o"; fi
}
RAPID="$SRC/robotlink/rapid_socket/rapid_message.cpp"
obj rapid_message "$RAPID"
obj egm_codec "$SRC/robotlink/egm/egm_codec.cpp"
obj egm_pb "$OUT/gen/egm/proto/egm.pb.cc"
for t in fuzz_rapid_command fuzz_rapid_reply fuzz_egm_robot fuzz_egm_sensor; do
  obj "$t" "$SRC/robotlink/fuzz/$t.cpp"
  objs=("$OUT/$t.o" "$OUT/rapid_message.o"); libs=()
  case $t in fuzz_egm_*) objs+=("$OUT/egm_codec.o" "$OUT/egm_pb.o"); libs=(-lprotobuf) ;; esac
  if newer "$OUT/$t" "${objs[@]}"; then "$CXX" "${FLAGS[@]}" "${objs[@]}" -o "$OUT/$t" "${libs[@]}"; fi
done

# Seed corpora: every shared RAPID vector; a few EGM messages from the protobuf text format.
rm -rf "$OUT/corpus_rapid" "$OUT/corpus_egm" && mkdir -p "$OUT/corpus_rapid" "$OUT/corpus_egm"
i=0
while IFS=$'\t' read -r expect msg note; do
  case "$expect" in \#*|"") continue ;; esac
  printf '%b' "$msg" > "$OUT/corpus_rapid/v$i"; i=$((i + 1))
done < "$SRC/docs/protocol_vectors.tsv"
printf 'A,1,0,158\n' > "$OUT/corpus_rapid/ack"
printf 'R,1,checksum,199\n' > "$OUT/corpus_rapid/reject"
printf 'header { seqno: 1 tm: 4 mtype: MSGTYPE_DATA }\nfeedBack { joints { joints: [0, 0, 0, 0, -80, -180] }\n cartesian { pos { x: 460 y: 0 z: 768 } orient { u0: 0.7071 u1: 0 u2: 0.7071 u3: 0 } }\n time { sec: 1 usec: 4000 } }\n' |
  protoc --proto_path="$SRC/robotlink" --encode=abb.egm.EgmRobot "$SRC/robotlink/egm/proto/egm.proto" > "$OUT/corpus_egm/robot"
printf 'header { seqno: 1 tm: 4 mtype: MSGTYPE_CORRECTION }\nplanned { cartesian { pos { x: 460 y: 0 z: 768 } orient { u0: 0.7071 u1: 0 u2: 0.7071 u3: 0 } } }\n' |
  protoc --proto_path="$SRC/robotlink" --encode=abb.egm.EgmSensor "$SRC/robotlink/egm/proto/egm.proto" > "$OUT/corpus_egm/sensor"

run() {  # name corpus max_len
  echo "fuzz: $1, $RUNS inputs"
  rm -rf "$OUT/work_$1" && mkdir -p "$OUT/work_$1"
  local rc=0
  "$OUT/$1" -runs="$RUNS" -max_len="$3" -print_final_stats=1 -artifact_prefix="$OUT/crash_$1_" \
    "$OUT/work_$1" "$2" > "$OUT/log_$1.txt" 2>&1 || rc=$?
  grep -E "^#[0-9]+.*DONE|ERROR|SUMMARY|^Done" "$OUT/log_$1.txt" || true
  [ "$rc" -eq 0 ] || echo "fuzz: $1 FAILED (exit $rc); see $OUT/log_$1.txt and $OUT/crash_$1_*"
  return "$rc"
}
status=0
run fuzz_rapid_command "$OUT/corpus_rapid" 128 || status=1
run fuzz_rapid_reply "$OUT/corpus_rapid" 128 || status=1
run fuzz_egm_robot "$OUT/corpus_egm" 1500 || status=1
run fuzz_egm_sensor "$OUT/corpus_egm" 1500 || status=1
exit $status
