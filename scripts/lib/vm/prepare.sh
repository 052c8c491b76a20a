# shellcheck shell=bash
# Builds the cache scripts/vmrun boots from, once per kernel version:
#   ${XDG_CACHE_HOME:-$HOME/.cache}/bldc-vm/<kernel version>/
#     linux-image-<kver>_*.deb   the Debian kernel package (apt-get download; never installed)
#     vmlinux                    the uncompressed ELF kernel (qemu boots it through PVH)
#     initrd.gz                  busybox + the CAN, virtio/9p and overlay modules + lib/vm/init
#     .complete                  written last, holding a hash of init and this file; the cache
#                                counts only when it is there and the hash matches
# Functions return 77 (with a reason on stderr) when a tool or the kernel package cannot be had.

VM_LIB_DIR="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"

# Modules the guest loads; modprobe --show-depends puts their dependencies first.
VM_MODULES=(can can-raw vcan virtio_pci 9pnet_virtio 9p overlay)

vm_skip() {
  bldc_log "skipped: $*"
  exit 77
}

# Tools needed on the host; 77 when one is missing.
vm_check_tools() {
  local tool
  for tool in qemu-system-x86_64 cpio depmod modprobe dpkg apt-get gzip python3; do
    command -v "${tool}" >/dev/null 2>&1 ||
      vm_skip "'${tool}' not found (run scripts/setup: packages qemu-system-x86 cpio kmod)"
  done
  [[ -x /bin/busybox ]] || vm_skip "/bin/busybox not found (package busybox-static)"
  if ldd /bin/busybox >/dev/null 2>&1; then
    vm_skip "/bin/busybox is dynamically linked (install busybox-static, not busybox)"
  fi
}

# The kernel package to use: BLDC_VM_KERNEL_PKG, else what linux-image-amd64 depends on.
vm_kernel_pkg() {
  if [[ -n ${BLDC_VM_KERNEL_PKG:-} ]]; then
    printf '%s\n' "${BLDC_VM_KERNEL_PKG}"
    return 0
  fi
  apt-cache depends linux-image-amd64 2>/dev/null |
    awk '/Depends: linux-image-[0-9]/ { print $2; exit }'
}

# Fills the cache for package $1 into directory $2 (no-op when $2/.complete exists).
vm_prepare() {
  local pkg="$1" dir="$2" stamp
  stamp="$(cat "${VM_LIB_DIR}/init" "${VM_LIB_DIR}/prepare.sh" | sha256sum | cut -d' ' -f1)"
  [[ -f ${dir}/.complete && $(<"${dir}/.complete") == "${stamp}" ]] && return 0
  rm -f "${dir}/.complete"
  local kver="${pkg#linux-image-}" start="${EPOCHREALTIME}"
  bldc_log "preparing the VM cache for ${kver} in ${dir} (once)"
  mkdir -p "${dir}"
  local work
  work="$(mktemp -d "${dir}/.work.XXXXXX")"
  # shellcheck disable=SC2064  # expand now: the trap must remove this very directory
  trap "rm -rf '${work}'" EXIT

  local deb
  deb="$(compgen -G "${dir}/${pkg}_*.deb" | head -n 1 || true)"
  if [[ -z ${deb} ]]; then
    bldc_log "apt-get download ${pkg}"
    if ! (cd "${work}" && apt-get download -q "${pkg}" >/dev/null 2>"${work}/download.log"); then
      sed 's/^/  /' "${work}/download.log" >&2
      vm_skip "could not download the kernel package ${pkg} (apt-get update? network?)"
    fi
    deb="$(compgen -G "${work}/${pkg}_*.deb" | head -n 1 || true)"
    [[ -n ${deb} ]] || vm_skip "apt-get download ${pkg} left no .deb"
    mv "${deb}" "${dir}/"
    deb="${dir}/$(basename "${deb}")"
  fi
  bldc_log "unpacking $(basename "${deb}")"
  dpkg -x "${deb}" "${work}/kpkg" || vm_skip "dpkg -x ${deb} failed"
  [[ -d ${work}/kpkg/lib/modules/${kver} ]] || vm_skip "${deb} has no lib/modules/${kver}"
  depmod -b "${work}/kpkg" "${kver}" || bldc_die "depmod -b failed"

  # The Debian vmlinuz is a bzImage with an XZ payload: unpack it to the ELF vmlinux so that
  # qemu boots it through the PVH entry (no SeaBIOS real mode, no XZ decompression under TCG).
  bldc_log "extracting vmlinux"
  python3 - "${work}/kpkg/boot/vmlinuz-${kver}" "${work}/vmlinux" <<'EOF' || bldc_die "no vmlinux"
import lzma, sys
data = open(sys.argv[1], "rb").read()
at = data.find(b"\xfd7zXZ\x00")
if at < 0:
    sys.exit("no XZ payload in " + sys.argv[1])
elf = lzma.LZMADecompressor(format=lzma.FORMAT_XZ).decompress(data[at:])
if elf[:4] != b"\x7fELF":
    sys.exit("the XZ payload is not an ELF kernel")
open(sys.argv[2], "wb").write(elf)
EOF

  bldc_log "building initrd.gz"
  local root="${work}/initramfs"
  mkdir -p "${root}"/{bin,dev,proc,sys,lower,upper,host,mods}
  cp /bin/busybox "${root}/bin/busybox"
  ln -s busybox "${root}/bin/sh"
  install -m 0755 "${VM_LIB_DIR}/init" "${root}/init"
  local -A seen=()
  local line ko name
  : >"${root}/mods/order"
  while read -r line; do
    [[ ${line} == insmod\ * ]] || continue
    ko="$(awk '{ print $2 }' <<<"${line}")"
    name="$(basename "${ko}")"
    [[ -n ${seen[${name}]:-} ]] && continue
    seen[${name}]=1
    case "${name}" in
      *.ko.xz) xz -dc "${ko}" >"${root}/mods/${name%.xz}"; name="${name%.xz}" ;;
      *.ko.zst) zstd -qdc "${ko}" >"${root}/mods/${name%.zst}"; name="${name%.zst}" ;;
      *) cp "${ko}" "${root}/mods/${name}" ;;
    esac
    printf '%s\n' "${name}" >>"${root}/mods/order"
  done < <(modprobe -d "${work}/kpkg" -S "${kver}" --show-depends -a "${VM_MODULES[@]}")
  [[ -s ${root}/mods/order ]] || bldc_die "modprobe --show-depends found no modules"
  (cd "${root}" && find . -print0 | cpio --null -o -H newc --quiet) | gzip -6 >"${work}/initrd.gz"

  mv "${work}/vmlinux" "${dir}/vmlinux"
  mv "${work}/initrd.gz" "${dir}/initrd.gz"
  cp "${root}/mods/order" "${dir}/modules.order"
  rm -rf "${work}"
  trap - EXIT
  printf '%s\n' "${stamp}" >"${dir}/.complete"
  bldc_log "VM cache ready in $(bldc_elapsed "${start}") s ($(tr '\n' ' ' <"${dir}/modules.order"))"
}
