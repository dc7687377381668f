#!/usr/bin/env bash
# A short run of every libFuzzer target under ASan + UBSan (what CI runs; the long runs are
# documented in tests/fuzz/README.md). Usage: smoke.sh SOURCE_DIR WORK_DIR [SECONDS_EACH]
#
# Builds the fuzz targets with clang in WORK_DIR/build (a separate build: libFuzzer and the
# sanitizers need clang, the main build may use gcc), then runs each for SECONDS_EACH on a
# fresh corpus grown from the committed seeds. Exits 77 (CTest's "skipped") when clang or
# its libFuzzer runtime is missing, so a machine without them says so instead of passing.
set -euo pipefail
src=$1 work=$2 seconds=${3:-15}
targets=(expr_fuzz scene_fuzz obj_fuzz exr_fuzz png_fuzz jpeg_fuzz deep_fuzz)

cxx=$(command -v clang++ || true)
if [ -z "$cxx" ]; then echo "fuzz smoke: skipped, clang++ is not installed (scripts/deps.sh installs it)"; exit 77; fi
probe=$(mktemp -d)
trap 'rm -rf "$probe"' EXIT
echo 'extern "C" int LLVMFuzzerTestOneInput(const unsigned char*, unsigned long) { return 0; }' >"$probe/p.cpp"
if ! "$cxx" -fsanitize=fuzzer "$probe/p.cpp" -o "$probe/p" 2>"$probe/err"; then
  echo "fuzz smoke: skipped, clang++ cannot link libFuzzer (libclang-rt-14-dev):"; cat "$probe/err"; exit 77
fi

mkdir -p "$work"
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S "$src" -B "$work/build" -DCMAKE_CXX_COMPILER="$cxx" -DCOMP_FUZZ=ON -DCOMP_BUILD_BENCH=OFF \
  -DCMAKE_BUILD_TYPE=Release "${launcher[@]}" >"$work/configure.log" || { cat "$work/configure.log"; exit 1; }
cmake --build "$work/build" -j"$(nproc)" --target "${targets[@]}" >"$work/build.log" 2>&1 || { tail -50 "$work/build.log"; exit 1; }

seeds_of() {
  case $1 in
    expr_fuzz) echo "$src/tests/data/scripts/good $src/tests/data/scripts/bad" ;;
    scene_fuzz) echo "$src/examples/scenes $src/tests/fuzz/seeds/scene" ;;
    obj_fuzz) echo "$src/tests/fuzz/seeds/obj" ;;
    exr_fuzz) echo "$src/tests/fuzz/seeds/exr" ;;
    png_fuzz) echo "$src/tests/fuzz/seeds/png" ;;
    jpeg_fuzz) echo "$src/tests/fuzz/seeds/jpeg" ;;
    deep_fuzz) echo "$src/tests/fuzz/seeds/deep" ;;
  esac
}
extra_of() {
  case $1 in
    scene_fuzz) echo "-dict=$src/tests/fuzz/scene.dict -max_len=16384" ;;
    exr_fuzz | png_fuzz | jpeg_fuzz | deep_fuzz) echo "-max_len=65536" ;;
    *) echo "-max_len=8192" ;;
  esac
}
status=0
for t in "${targets[@]}"; do
  corpus="$work/corpus/$t"
  rm -rf "$corpus" && mkdir -p "$corpus"
  # shellcheck disable=SC2046
  if (cd "$work" && "$work/build/tests/fuzz/$t" -max_total_time="$seconds" -rss_limit_mb=2048 -print_final_stats=1 \
        $(extra_of "$t") "$corpus" $(seeds_of "$t") >"$work/$t.log" 2>&1); then
    echo "fuzz smoke: $t: $(grep -m1 -o 'stat::number_of_executed_units: *[0-9]*' "$work/$t.log" | grep -o '[0-9]*$') executions, no crash"
  else
    echo "fuzz smoke: $t FAILED (crash input in $work):"; tail -60 "$work/$t.log"; status=1
  fi
done
exit $status
