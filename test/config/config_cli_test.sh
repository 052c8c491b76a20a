#!/usr/bin/env bash
# The configuration through the real programs: the shipped example is the defaults of both
# (--print-config equal with and without it), --print-config re-reads to itself, flags override
# the file, bad files exit 2 naming the key and the file, and a drive and an emulator started
# from one file agree (a short lockstep run).
#   config_cli_test.sh BLDC_DRIVE BLDC_PLANT CONFIG_DIR WORKDIR
set -euo pipefail
drive=$1 plant=$2 config=$3 work=$4
rm -rf "${work}" && mkdir -p "${work}" && cd "${work}"
fail() { echo "FAIL: $*" >&2; exit 1; }

for prog in "${drive}" "${plant}"; do
  name=$(basename "${prog}")
  "${prog}" --print-config > "${name}.defaults.toml"
  "${prog}" --config "${config}/paper.toml" --print-config > "${name}.paper.toml"
  cmp "${name}.defaults.toml" "${name}.paper.toml" ||
    fail "${name}: config/paper.toml does not give the defaults"
  "${prog}" --config "${name}.paper.toml" --print-config > "${name}.again.toml"
  cmp "${name}.paper.toml" "${name}.again.toml" || fail "${name}: --print-config does not re-read to itself"
  "${prog}" --config "${config}/bench-can.toml" --print-config > "${name}.can.toml" ||
    fail "${name}: config/bench-can.toml rejected"
  grep -qx 'kind = "can" *# emulator or can' "${name}.can.toml" || fail "${name}: bench-can is not CAN"

  # Flags override the file.
  "${prog}" --config "${config}/paper.toml" --period-us 200 --print-config > "${name}.flag.toml"
  grep -q '^period_us = 200.0 ' "${name}.flag.toml" || fail "${name}: --period-us did not override"

  # Each class of error: exit 2 and the key and the file (and line) named.
  printf '[motor]\nRs_Ohm = 0.7\nRss_Ohm = 1\n' > unknown.toml
  printf '[motor]\nRs_Ohm = "0.7"\n' > type.toml
  printf '[motor]\nRs_Ohm = -0.7\n' > range.toml
  printf '[loop]\nperiod_us = 0.5\n' > flag_range.toml
  for case in "unknown.toml:3:11: unknown key 'motor.Rss_Ohm'" \
              "type.toml:2:10: motor.Rs_Ohm: expected a number" \
              "range.toml:2:10: motor.Rs_Ohm: " \
              "flag_range.toml:2:13: loop.period_us:"; do
    file=${case%%:*}
    set +e
    "${prog}" --config "${file}" --print-config > out.txt 2> err.txt
    rc=$?
    set -e
    [[ ${rc} == 2 ]] || fail "${name} --config ${file}: exit ${rc}, not 2"
    grep -qF -- "${case}" err.txt || fail "${name} --config ${file}: '$(cat err.txt)' lacks '${case}'"
  done
done

# One file for both: the drive's period and timing come from the same file as the emulator's.
printf '[loop]\nperiod_us = 200.0\ntiming = "lockstep"\n[driver]\nsocket = "%s/plant.sock"\n' \
  "${work}" > pair.toml
"${plant}" --config pair.toml --no-lcm --quiet & plant_pid=$!
trap 'kill "${plant_pid}" 2>/dev/null || true' EXIT
for _ in $(seq 100); do [[ -S plant.sock ]] && break; sleep 0.1; done
"${drive}" --config pair.toml --no-lcm --run paper --identification-s 0.05 --control-s 0.2 \
  --exit-when-done --exit-on-fault --summary summary.json > drive.out 2> drive.err ||
  fail "drive from pair.toml: $(cat drive.err)"
grep -q 'period 200 us' drive.err || fail "the drive did not take the file's period: $(cat drive.err)"
echo "config through the real programs: ok"
