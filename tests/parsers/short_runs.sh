#!/usr/bin/env bash
# The short coverage-guided runs of the parser targets (docs/testing.md,
# "Parser targets"), part of the check .ci/run makes: builds the preset
# `parsers` (clang 14, ASan + UBSan, libFuzzer) and runs every target from
# its seeds with its dictionary for a fixed number of executions from a
# fixed seed, so that a run makes the same inputs every time. Any finding
# (a crash, a sanitizer report, a leak, an exception other than InputError,
# an input over -timeout or -rss_limit_mb) ends the script non-zero, with
# the log's end and the input libFuzzer saved.
#
#   tests/parsers/short_runs.sh [TARGET...]    # default: all six
#
# Needs Debian 12's clang and libclang-rt-14-dev (scripts/setup.sh).
set -euo pipefail
cd "$(dirname "$0")/../.."

# Executions per target, the seeds' included: each takes 17-32 s on two
# shared cores (the figures are in docs/testing.md).
declare -A runs=([obj]=40000 [json]=80000 [gltf]=120000 [points]=250000 [solution]=120000 [mesh]=2000)
declare -A dict=([obj]=obj [json]=json [gltf]=gltf [points]=points [solution]=solution [mesh]=obj)
targets=("$@")
((${#targets[@]})) || targets=(obj json gltf points solution mesh)
for t in "${targets[@]}"; do
  [[ -v "runs[$t]" ]] || { echo "short_runs: no target '$t'" >&2; exit 2; }
done

cmake --preset parsers >/dev/null
cmake --build --preset parsers

# Address randomisation off, so that a run makes the same inputs each time;
# where the kernel or a container refuses (personality is often filtered),
# the runs go on with it, deterministic in their inputs but for that.
norandom=(setarch "$(uname -m)" -R)
"${norandom[@]}" true 2>/dev/null || norandom=()

bin=build/parsers/tests/parsers
work=build/parsers/short_runs
failed=()
for t in "${targets[@]}"; do
  rm -rf "$work/$t"
  mkdir -p "$work/$t/seeds" "$work/$t/corpus" "$work/$t/artifacts" "$work/$t/tmp"
  # The seeds the replay parsers.$t reads: the folders and endings CMake
  # wrote, one argument a line, in the replay's `--ext=` syntax.
  ending=
  while IFS= read -r arg; do
    if [[ $arg == --ext=* ]]; then
      ending=${arg#--ext=}
      continue
    fi
    for f in "$arg"/*"$ending"; do
      [[ -f $f ]] && cp "$f" "$work/$t/seeds/"
    done
  done <"$bin/parse_$t.seeds"
  log=$work/$t.log
  start=$(date +%s)
  # -timeout and -rss_limit_mb are far above what an input takes here
  # (under a second, under 600 MB), so that a slower machine does not
  # report a slow input as a defect.
  if PENUMBRA_PARSER_FOLDER="$work/$t/input" TMPDIR="$PWD/$work/$t/tmp" "${norandom[@]}" \
     "$bin/parse_$t" -seed=1 -runs="${runs[$t]}" -dict="tests/parsers/${dict[$t]}.dict" \
       -reload=0 -timeout=60 -rss_limit_mb=4096 -print_final_stats=1 \
       -artifact_prefix="$work/$t/artifacts/" "$work/$t/corpus" "$work/$t/seeds" >"$log" 2>&1; then
    echo "short_runs: $t: $(grep -E '^#[0-9]+[[:space:]]+DONE' "$log" | tail -1 | tr -s ' '), $(( $(date +%s) - start )) s"
  else
    echo "short_runs: $t FAILED after $(( $(date +%s) - start )) s; the end of $log:" >&2
    tail -n 60 "$log" >&2
    ls "$work/$t/artifacts/" >&2
    failed+=("$t")
  fi
done
if ((${#failed[@]})); then
  echo "short_runs: found a defect: ${failed[*]} (inputs in $work/<target>/artifacts/)" >&2
  exit 1
fi
echo "short_runs: ${#targets[@]} targets, nothing found"
