#!/usr/bin/env bash
# The paper's scenario through real SocketCAN: bldc-drive --driver can against bldc-plant as a
# virtual inverter on vcan0, both lockstep, noise-free and at 20 dB; the same runs over the
# emulator socket; the summaries compared (test/can/compare_summaries.py); candump -L of each
# CAN run decoded with the DBC (test/can/dbc_check.py --candump). Then the faults over CAN: the
# inverter killed (the drive's feedback timeout), the drive killed (the inverter's watchdog and
# its Fault frame on the bus), and the start-up errors (no interface, interface down, nobody on
# the node, bad node id). Run inside the VM by scripts/vmrun (ctest PaperOverVcanInVm):
#   test/can/paper_over_vcan.sh BUILD_DIR OUT_DIR PYTHON
set -uo pipefail
build="$1"
out="$2"
python="$3"
src="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
plant="${build}/plant/app/bldc-plant"
drive="${build}/src/server/bldc-drive"
dbc="${src}/../../drivers/can/bldc_inverter.dbc"
node=3
mkdir -p "${out}"
failures=0

say() { printf '[paper_over_vcan] %s\n' "$*"; }
fail() {
  say "FAIL: $*"
  failures=$((failures + 1))
}
elapsed() { awk -v a="$1" -v b="${EPOCHREALTIME}" 'BEGIN { printf "%.1f", b - a }'; }

# expect_fail CODE PATTERN CMD...: CMD must exit CODE and print PATTERN on stderr.
expect_fail() {
  local code="$1" pattern="$2"
  shift 2
  local err rc
  err="$("$@" 2>&1 >/dev/null)"
  rc=$?
  if [[ ${rc} -ne ${code} ]]; then
    fail "'$*' exited ${rc}, expected ${code}: ${err}"
  elif [[ ${err} != *"${pattern}"* ]]; then
    fail "'$*' printed '${err}', expected '${pattern}'"
  else
    say "ok: '$*' -> exit ${rc}: ${err%%$'\n'*}"
  fi
}

wait_gone() {  # wait_gone PID SECONDS
  local k
  for ((k = 0; k < $2 * 10; ++k)); do
    kill -0 "$1" 2>/dev/null || return 0
    sleep 0.1
  done
  return 1
}

stop() {  # stop PID...: SIGTERM, then SIGKILL after 5 s
  local p
  for p in "$@"; do kill "${p}" 2>/dev/null || true; done
  for p in "$@"; do
    wait_gone "${p}" 5 || kill -9 "${p}" 2>/dev/null || true
    wait "${p}" 2>/dev/null || true
  done
}

# candump at SCHED_FIFO with a 4 MiB socket buffer: on the VM's one vCPU a normal-priority
# candump is starved and its socket overflows (the check below counts alive-counter gaps).
start_candump() { chrt -f 10 candump -r 4194304 -L vcan0 >"$1" & }

# --- start-up errors ---------------------------------------------------------------------
expect_fail 1 "no CAN interface 'nope0'" "${drive}" --driver can --can-if nope0 --no-lcm
ip link add dev vcan1 type vcan 2>/dev/null || true
expect_fail 1 "is down" "${drive}" --driver can --can-if vcan1 --no-lcm
expect_fail 2 "--node-id" "${drive}" --driver can --can-if vcan0 --node-id 16 --no-lcm
expect_fail 1 "no Feedback (ID 0x183)" "${drive}" --driver can --can-if vcan0 --node-id 3 \
  --timing lockstep --can-open-timeout-ms 300 --no-lcm
expect_fail 1 "no CAN interface 'nope0'" "${plant}" --can-if nope0 --no-lcm --quiet

# scripts/can-up: a virtual interface, and the inverter's Heartbeat found on it.
canup="${src}/../../scripts/can-up"
expect_fail 1 "no interface 'nope0'" "${canup}" --if nope0
expect_fail 1 "not a CAN controller" "${canup}" --if lo --no-listen
"${canup}" --vcan --if vcan2 >/dev/null 2>&1 || fail "can-up --vcan --if vcan2 failed"
"${plant}" --can-if vcan2 --node-id 5 --timing lockstep --no-lcm --quiet &
p=$!
sleep 0.5
if out_up="$("${canup}" --vcan --if vcan2 --node-id 5 2>&1)" && [[ ${out_up} == *"inverter node 5 is there"* ]]; then
  say "ok: can-up found the Heartbeat of node 5 on vcan2"
else
  fail "can-up --node-id 5 did not find the virtual inverter: ${out_up}"
fi
expect_fail 1 "no Heartbeat from inverter node 6" "${canup}" --vcan --if vcan2 --node-id 6
stop "${p}"

# --- the paper's scenario, emulator link and CAN ---------------------------------------------
common_drive=(--timing lockstep --run paper --exit-when-done --exit-on-fault --no-lcm)
both=()  # flags both programs of the next runs take (period, actuation delay)
run_timeout=120  # s per run: a hung run fails here, not at the VM's timeout

run_emulator() {  # run_emulator NAME PLANT_ARGS...
  local name="$1" sock="/tmp/bldc-vm-${1}.sock"
  shift
  local t0 p rc
  t0="${EPOCHREALTIME}"
  "${plant}" --socket "${sock}" --timing lockstep --no-lcm --quiet "${both[@]}" "$@" &
  p=$!
  timeout "${run_timeout}" "${drive}" --socket "${sock}" "${common_drive[@]}" "${both[@]}" \
    --summary "${out}/${name}.json" \
    >"${out}/${name}.txt" 2>"${out}/${name}.err"
  rc=$?
  stop "${p}"
  say "${name}: emulator link, exit ${rc}, $(elapsed "${t0}") s"
  [[ ${rc} -eq 0 ]] || { fail "${name}: bldc-drive exited ${rc}"; cat "${out}/${name}.err"; }
}

run_can() {  # run_can NAME PLANT_ARGS...
  local name="$1"
  shift
  local t0 d p rc
  t0="${EPOCHREALTIME}"
  start_candump "${out}/${name}.candump"
  d=$!
  "${plant}" --can-if vcan0 --node-id "${node}" --timing lockstep --no-lcm "${both[@]}" "$@" \
    2>"${out}/${name}.plant.err" &
  p=$!
  sleep 0.3
  timeout "${run_timeout}" "${drive}" --driver can --can-if vcan0 --node-id "${node}" \
    --true-params paper "${common_drive[@]}" "${both[@]}" --summary "${out}/${name}.json" \
    >"${out}/${name}.txt" 2>"${out}/${name}.err"
  rc=$?
  stop "${p}"
  sleep 0.2
  stop "${d}"
  say "${name}: CAN link, exit ${rc}, $(elapsed "${t0}") s, $(wc -l <"${out}/${name}.candump") frames"
  [[ ${rc} -eq 0 ]] || { fail "${name}: bldc-drive exited ${rc}"; cat "${out}/${name}.err"; }
  cat "${out}/${name}.plant.err"
}

run_emulator emulator_nf --no-noise
run_can can_nf --no-noise
run_emulator emulator_20db --snr-db 20 --seed 1
run_can can_20db --snr-db 20 --seed 1
cat "${out}/can_nf.txt"

# The peak current within 0.15 A: the identification's commutated current loop feeds back the
# Feedback's currents and angle, which CAN carries in steps (10 mA, 2pi/65536 rad; voltages in
# 10 mV), and the loop carries that into the trajectory (0.06-0.07 A at the peak, measured).
"${python}" "${src}/compare_summaries.py" --reference "${out}/emulator_nf.json" \
  --candidate "${out}/can_nf.json" --estimate-rel-tol 1e-3 --rms-abs-tol 0.05 \
  --peak-i-abs-tol 0.15 || fail "noise-free: CAN summary differs from the emulator link's"
# At 20 dB only the estimates compare: with no true state on CAN the drive scores tracking and
# peaks on the noisy measured speed and currents (the emulator link scores them on the truth).
"${python}" "${src}/compare_summaries.py" --reference "${out}/emulator_20db.json" \
  --candidate "${out}/can_20db.json" --estimate-rel-tol 2e-3 --estimates-only ||
  fail "20 dB: CAN estimates differ from the emulator link's"
# Delay-aware control over CAN: at 250 us the virtual inverter applies each set-point a period
# late, as hardware does, and the drive predicts over it (its default for that delay in
# lockstep). Noise-free: CAN scores on the measured speed, which is then the true one.
both=(--period-us 250)
run_emulator emulator_250us --no-noise
both=(--period-us 250 --setpoint-delay-periods 1)
run_emulator emulator_250us_delayed --no-noise
run_can can_250us_delayed --no-noise
both=()
# The transport: the Feedback reports the voltage that drove each period (the delayed stage's,
# from the port), so CAN gives the delayed emulator link's run.
"${python}" "${src}/compare_summaries.py" --reference "${out}/emulator_250us_delayed.json" \
  --candidate "${out}/can_250us_delayed.json" --estimate-rel-tol 1e-3 --rms-abs-tol 0.05 \
  --peak-i-abs-tol 0.15 || fail "250 us delayed: CAN summary differs from the emulator link's"
# The delay-aware law against the undelayed run (issue 15's target is 1.2 x; 1.35 x in the
# second window when last measured): guarded against regressions at 1.5 x.
"${python}" "${src}/compare_summaries.py" --reference "${out}/emulator_250us.json" \
  --candidate "${out}/can_250us_delayed.json" --estimate-rel-tol 1e-3 --rms-max-ratio 1.5 ||
  fail "250 us: delayed CAN tracking beyond 1.5 x the undelayed emulator link's"

for name in can_nf can_20db can_250us_delayed; do
  "${python}" "${src}/dbc_check.py" --dbc "${dbc}" --candump "${out}/${name}.candump" \
    --node "${node}" --expect Command --expect Feedback --expect Heartbeat ||
    fail "${name}: candump does not decode with the DBC"
done

# --- faults over CAN ---------------------------------------------------------------------------
# The inverter dies mid-run: the drive's lockstep reply timeout (200 ms) is a feedback timeout,
# FAULT, exit 1 with the reason in the summary.
"${plant}" --can-if vcan0 --node-id "${node}" --timing lockstep --no-lcm --quiet --no-noise &
p=$!
sleep 0.3
"${drive}" --driver can --can-if vcan0 --node-id "${node}" --timing lockstep --run paper \
  --control-s 600 --exit-on-fault --no-lcm --summary "${out}/lost.json" >/dev/null \
  2>"${out}/lost.err" &
dr=$!
sleep 2
kill -9 "${p}"
t_kill="${EPOCHREALTIME}"
if wait_gone "${dr}" 10; then
  wait "${dr}"
  rc=$?
  say "inverter killed: drive exit ${rc} $(elapsed "${t_kill}") s after the kill"
  [[ ${rc} -eq 1 ]] || fail "inverter killed: drive exit ${rc}, expected 1"
  # The CAN driver's silence watchdog (100 ms) names it link_lost at the 200 ms reply timeout.
  fault="$("${python}" -c 'import json,sys; f=json.load(open(sys.argv[1]))["faults"]; print(f[0]["name"] + ": " + f[0]["reason"] if f else "none")' "${out}/lost.json")"
  say "inverter killed: the drive's fault: ${fault}"
  [[ ${fault} == link_lost* || ${fault} == feedback_timeout* ]] ||
    fail "inverter killed: expected link_lost or feedback_timeout, got ${fault}"
else
  fail "inverter killed: the drive did not exit within 10 s"
  kill -9 "${dr}"
fi

# The drive dies mid-run: the inverter's command watchdog (500 ms lockstep default, 250 ms here)
# opens the bridge and puts a Fault frame with the watchdog bit on the bus. Not shorter: under
# qemu's emulated CPU a lockstep round trip takes up to 47 ms, and with the host loaded a 50 ms
# watchdog once tripped while the drive was still alive (2 trips counted, not 1). The drive is
# told the inverter's watchdog, or its wait for the fit outlasts it.
start_candump "${out}/watchdog.candump"
d=$!
"${plant}" --can-if vcan0 --node-id "${node}" --timing lockstep --no-lcm --no-noise \
  --watchdog-ms 250 2>"${out}/watchdog.plant.err" &
p=$!
sleep 0.3
"${drive}" --driver can --can-if vcan0 --node-id "${node}" --timing lockstep --run paper \
  --control-s 600 --can-inverter-watchdog-ms 250 --no-lcm >/dev/null 2>&1 &
dr=$!
sleep 2
kill -9 "${dr}"
wait "${dr}" 2>/dev/null
sleep 1
stop "${p}"
sleep 0.2
stop "${d}"
cat "${out}/watchdog.plant.err"
"${python}" "${src}/dbc_check.py" --dbc "${dbc}" --candump "${out}/watchdog.candump" \
  --node "${node}" --expect Fault --expect-fault-bits 1 ||
  fail "drive killed: no watchdog Fault frame on the bus"
grep -q "1 watchdog trips" "${out}/watchdog.plant.err" ||
  fail "drive killed: the inverter did not count one watchdog trip"

if [[ ${failures} -ne 0 ]]; then
  say "${failures} failure(s)"
  exit 1
fi
say "all checks passed"
