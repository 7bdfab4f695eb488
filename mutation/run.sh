#!/usr/bin/env bash
# Mutation score of the model modules (docs/testing.md): one cosmic-ray session per module, one
# process, each module's mutants tested by the few fast test files that exercise it.
# Usage: mutation/run.sh [--survivors] [module ...]   (default: forces integrator excitations), from
# any directory, with the package's venv active (python and cosmic-ray on PATH). --survivors tests
# again only the mutants that survived the last session of each module (after adding tests). The
# tracked files are copied to a scratch folder and mutated there, so the working tree is never
# touched; the sessions (SQLite) and reports come back to mutation/sessions/ (ignored by git).
set -euo pipefail
survivors=0
if [[ "${1:-}" == "--survivors" ]]; then survivors=1; shift; fi
root="$(cd "$(dirname "$0")/.." && pwd)"
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT
(cd "$root" && git ls-files -z | xargs -0 cp --parents -t "$scratch" && mkdir -p "$scratch/mutation" && cp mutation/*.py mutation/*.toml "$scratch/mutation/")
mkdir -p "$root/mutation/sessions"
cd "$scratch"
export PYTEST_ADDOPTS="-p mutation.isolate"
for m in ${@:-forces integrator excitations}; do
  session="$root/mutation/sessions/$m.sqlite"
  if [[ $survivors == 1 ]]; then
    python mutation/reset_survivors.py "$session"
  else
    rm -f "$session"
    cosmic-ray init "mutation/$m.toml" "$session"
    python mutation/skip_annotations.py "$session"
  fi
  cosmic-ray exec "mutation/$m.toml" "$session"
  cr-report "$session" --show-pending > "$root/mutation/sessions/$m.txt"
  tail -n 3 "$root/mutation/sessions/$m.txt"
done
