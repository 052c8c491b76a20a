#!/usr/bin/env bash
# bldc-drive.service as installed, under systemd as PID 1: the README's "Running the drive as a
# service" is this script's output. In a VM booted by scripts/vmrun --systemd (everything it
# writes lands in the VM's RAM overlay and is discarded):
#   scripts/vmrun --systemd -- test/ctl/service_in_vm.sh BUILD_DIR
# it installs BUILD_DIR into /opt/bldc and the unit, its defaults and the user bldc as the
# README's "Install" says, starts the virtual inverter on vcan0 as a unit (systemd-run), then
# runs `systemctl start bldc-drive` and, as a person would, systemctl status, bldc-ctl identify,
# bldc-ctl watch in a terminal (tmux, its screen captured) and bldc-ctl list. Each command is
# printed with a "$ " in front of its output. Exit 0 when the unit came up as the user bldc with
# every real-time grant (--require-rt), and bldc-ctl reached it. Whether the motor gets
# identified is not checked: an emulated CPU (qemu without KVM) wakes too late for 250 us and
# the drive latches overrun_burst, as it must.
set -euo pipefail
build="$(cd "$1" && pwd -P)"
cd "$(mktemp -d)"
prefix=/opt/bldc
node=3
export PATH="${prefix}/bin:${PATH}"
export COLUMNS=140  # the serial console reports no width: systemctl status would cut at 80

say() { printf '[service_in_vm] %s\n' "$*" >&2; }
show() {  # show CMD...: the command as typed, then its output
  printf '$ %s\n' "$*"
  "$@"
}

[[ -d /run/systemd/system ]] || { say "systemd is not PID 1 (run me under scripts/vmrun --systemd)"; exit 1; }
# The unit pins the control thread to CPU 1 (BLDC_CPU): BLDC_VM_SMP=2.
[[ $(nproc) -ge 2 ]] || { say "one CPU: the unit's --cpu 1 needs two (BLDC_VM_SMP=2)"; exit 1; }

# --- install, as the README's "Install" says ---------------------------------------------------
cmake --install "${build}" --prefix "${prefix}" >/dev/null
cp "${prefix}/share/bldc/systemd/bldc-drive.service" /etc/systemd/system/
mkdir -p /etc/sysusers.d
cp "${prefix}/share/bldc/sysusers/bldc-sysusers.conf" /etc/sysusers.d/bldc.conf
systemd-sysusers
# No udevd runs on this root: apply the udev rule's one line by hand.
chgrp bldc /dev/cpu_dma_latency
chmod 0660 /dev/cpu_dma_latency
# The unit's defaults file with the virtual inverter's interface and node.
sed -e "s/^BLDC_CAN_IF=.*/BLDC_CAN_IF=vcan0/" -e "s/^BLDC_NODE_ID=.*/BLDC_NODE_ID=${node}/" \
  "${prefix}/share/bldc/systemd/bldc-drive.default" >/etc/default/bldc-drive
systemctl daemon-reload

# --- the virtual inverter, then the drive --------------------------------------------------------
show grep -v '^#' /etc/default/bldc-drive
show systemd-run --unit bldc-plant --quiet "${prefix}/bin/bldc-plant" --can-if vcan0 \
  --node-id "${node}" --timing realtime --period-us 250 --cpu 0 --quiet
sleep 2
show systemctl start bldc-drive
sleep 3
show systemctl status bldc-drive --no-pager
systemctl is-active --quiet bldc-drive || { say "FAIL: bldc-drive is not active"; exit 1; }
user="$(ps -o user= -p "$(systemctl show -p MainPID --value bldc-drive)")"
[[ ${user} == bldc ]] || { say "FAIL: bldc-drive runs as '${user}', not bldc"; exit 1; }

# --- the console, as a person uses it --------------------------------------------------------------
tmux=(tmux -L vm -f /dev/null)
"${tmux[@]}" new-session -d -s w -x 110 -y 24 "TERM=tmux-256color bldc-ctl watch"
show bldc-ctl identify --then-control 5 || true
for ((k = 0; k < 60; ++k)); do  # Python starts slowly on an emulated CPU
  "${tmux[@]}" capture-pane -p -t w | grep -q '^loop ' && break
  sleep 0.5
done
sleep 2
printf '$ bldc-ctl watch\n'
"${tmux[@]}" capture-pane -p -t w |
  awk '{ line[NR] = $0 } NF { n = NR } END { for (i = 1; i <= n; ++i) print line[i] }'
"${tmux[@]}" kill-server
show bldc-ctl list | tee list.txt
grep -q '^BLDC ' list.txt || { say "FAIL: bldc-ctl list does not list BLDC"; exit 1; }
show systemctl stop bldc-drive
show journalctl -u bldc-drive --no-pager -o short-monotonic --lines 6
