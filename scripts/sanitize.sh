#!/usr/bin/env bash
# Runs the whole test suite under AddressSanitizer with UndefinedBehaviorSanitizer (build-asan/),
# then under ThreadSanitizer (build-tsan/: the live runtime's threads, the worker thread of the
# refinements, the sockets' io threads). Any report fails the run.
# Usage: bash scripts/sanitize.sh [address|thread]   (both when not given)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
kinds=("${1:-address}")
[[ $# -eq 0 ]] && kinds=(address thread)

for kind in "${kinds[@]}"; do
  case "$kind" in
    address)
      dir=build-asan
      flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
      # The USB tests run under umockdev's LD_PRELOAD library, which loads before ASan's runtime.
      export ASAN_OPTIONS=verify_asan_link_order=0:detect_leaks=1
      export UBSAN_OPTIONS=print_stacktrace=1
      targets=(--target all)
      skipped=()
      ;;
    thread)
      dir=build-tsan
      flags="-fsanitize=thread"
      export TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1
      # umockdev's preloaded library intercepts calls ThreadSanitizer must see first: the USB
      # emulation tests stay with the other two builds.
      targets=(--target mocapseg_tests mocapseg)
      skipped=(-E _NOT_BUILT)
      ;;
    *)
      echo "sanitize.sh: unknown sanitizer '$kind' (address or thread)" >&2
      exit 2
      ;;
  esac
  cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMOCAPSEG_BUILD_BENCH=OFF \
    -DCMAKE_CXX_FLAGS="$flags" >/dev/null
  cmake --build "$dir" -j"$(nproc)" "${targets[@]}"
  ctest --test-dir "$dir" --output-on-failure -j"$(nproc)" --timeout 900 "${skipped[@]}"
done
