#!/bin/bash
# Builds and runs the libFuzzer targets of libhydrofiber in a clang build of
# its own (it never touches the ordinary build).
#
#   run.sh build SRC DIR              configure and build the fuzzers in DIR
#   run.sh run   SRC DIR NAME SECONDS run fuzz_NAME for SECONDS on a copy of
#                                     SRC/tests/fuzz/corpus_NAME (new inputs stay in DIR)
#   run.sh all   [SECONDS]            both, for every fuzzer (from a checkout; DIR = build-fuzz)
#
# Exit status: 0 clean, 1 a crash, leak, sanitizer report or timeout (the
# reproducer is printed and kept in DIR/artifacts), 77 clang or libFuzzer is
# missing (the ctests report SKIP). Set CLANG to choose the compiler.
set -uo pipefail
mode=${1:-all}
skip() { echo "SKIP: $*"; exit 77; }

find_clang() {
  local c
  for c in ${CLANG:-} clang clang-19 clang-18 clang-17 clang-16 clang-15 clang-14; do
    if command -v "$c" >/dev/null 2>&1; then echo "$c"; return 0; fi
  done
  return 1
}

do_build() {
  local src=$1 dir=$2 cc
  cc=$(find_clang) || skip "no clang (Debian: apt-get install clang libclang-rt-14-dev)"
  # libFuzzer present?
  local probe
  probe=$(mktemp -d)
  printf '#include <stdint.h>\n#include <stddef.h>\nint LLVMFuzzerTestOneInput(const uint8_t *d, size_t n) { (void)d; (void)n; return 0; }\n' > "$probe/p.c"
  if ! "$cc" -fsanitize=fuzzer,address,undefined "$probe/p.c" -o "$probe/p" >/dev/null 2>&1; then
    rm -rf "$probe"
    skip "$cc cannot link libFuzzer with ASan+UBSan (Debian: apt-get install libclang-rt-14-dev)"
  fi
  rm -rf "$probe"
  echo "== fuzz build with $cc in $dir"
  cmake -S "$src" -B "$dir" -DCMAKE_C_COMPILER="$cc" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DHF_BUILD_FUZZERS=ON -DHF_SANITIZE="address;undefined;fuzzer-no-link" -DHF_WERROR=OFF \
    -DHF_BUILD_SHARED=OFF -DHF_BUILD_EXAMPLES=OFF -DHF_BUILD_TESTS=ON >"$dir.configure.log" 2>&1 \
    || { cat "$dir.configure.log"; echo "fuzz build: configure failed"; exit 1; }
  cmake --build "$dir" -j2 --target fuzz_scene fuzz_positions >"$dir.build.log" 2>&1 \
    || { tail -n 50 "$dir.build.log"; echo "fuzz build: build failed"; exit 1; }
  echo "fuzz build: ok ($dir/tests/fuzz_scene, $dir/tests/fuzz_positions)"
}

do_run() {
  local src=$1 dir=$2 name=$3 secs=$4
  local exe=$dir/tests/fuzz_$name
  if [[ ! -x "$exe" ]]; then
    [[ -f "$dir.build.log" ]] || skip "no fuzz build in $dir (fuzz_build was skipped)"
    echo "missing $exe"; exit 1
  fi
  local corpus=$dir/corpus_$name artifacts=$dir/artifacts/$name
  mkdir -p "$corpus" "$artifacts"
  cp -n "$src/tests/fuzz/corpus_$name"/* "$corpus"/ 2>/dev/null || true
  local log=$dir/fuzz_$name.log dict=()
  [[ -f "$src/tests/fuzz/$name.dict" ]] && dict=(-dict="$src/tests/fuzz/$name.dict")
  echo "== fuzz_$name for ${secs}s (corpus $corpus, artifacts $artifacts)"
  ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=1:abort_on_error=0 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 OPENBLAS_NUM_THREADS=1 \
    "$exe" -max_total_time="$secs" -max_len=8192 -timeout=25 -rss_limit_mb=2048 -malloc_limit_mb=1024 \
      -error_exitcode=1 -timeout_exitcode=1 -print_final_stats=1 \
      "${dict[@]}" -artifact_prefix="$artifacts/" "$corpus" >"$log" 2>&1
  local rc=$?
  grep -E '^#[0-9]+ *DONE|stat::number_of_executed_units|stat::peak_rss_mb' "$log" | tail -n 3
  if [[ $rc -ne 0 ]] || grep -qE 'ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error:' "$log"; then
    tail -n 60 "$log"
    echo "fuzz_$name: FAILED (exit $rc); reproducers:"
    ls -l "$artifacts"
    for f in "$artifacts"/*; do [[ -f "$f" ]] && { echo "--- $f (base64):"; base64 "$f" | head -c 4000; echo; }; done
    exit 1
  fi
  echo "fuzz_$name: ok, ${secs}s, corpus $(ls "$corpus" | wc -l) inputs"
}

case $mode in
  build) do_build "$2" "$3" ;;
  run) do_run "$2" "$3" "$4" "$5" ;;
  all)
    src=$(cd "$(dirname "$0")/../.." && pwd)
    secs=${2:-${HF_FUZZ_TIME:-60}}
    dir=${HF_FUZZ_DIR:-$src/build-fuzz}
    do_build "$src" "$dir"
    rc=0
    for n in scene positions; do (do_run "$src" "$dir" "$n" "$secs") || rc=1; done
    exit $rc ;;
  *) echo "usage: $0 build SRC DIR | run SRC DIR NAME SECONDS | all [SECONDS]"; exit 2 ;;
esac
