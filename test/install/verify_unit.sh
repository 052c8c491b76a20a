#!/usr/bin/env bash
# verify_unit.sh UNIT PROGRAM: systemd-analyze verify of the installed bldc-drive.service.
# Exit 77 (ctest: skipped) where systemd-analyze is missing. verify loads the unit as systemd
# would and fails on unknown keys, bad values and an ExecStart that is not executable.
set -euo pipefail
unit="$1"
program="$2"
if ! command -v systemd-analyze >/dev/null 2>&1; then
  echo "skipped: no systemd-analyze (apt-get install systemd)"
  exit 77
fi
grep -q "^ExecStart=${program} " "${unit}" || { echo "ExecStart is not ${program}"; exit 1; }
# A copy with the unit's own name, alone in a folder: verify takes the name from the file.
dir="$(mktemp -d)"
trap 'rm -rf "${dir}"' EXIT
cp "${unit}" "${dir}/bldc-drive.service"
out="$(SYSTEMD_LOG_LEVEL=notice systemd-analyze verify --man=no "${dir}/bldc-drive.service" 2>&1)" || {
  printf '%s\n' "${out}"
  exit 1
}
printf '%s\n' "${out}"
# verify exits 0 on some problems it only prints; a line naming our unit is one.
if grep -q "bldc-drive.service" <<<"${out}"; then
  echo "systemd-analyze verify reported problems in bldc-drive.service"
  exit 1
fi
echo "systemd-analyze verify: bldc-drive.service ok"
