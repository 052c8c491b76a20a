# shellcheck shell=bash
# Helpers sourced by scripts/*: where things live, logging, and the idempotent steps of
# scripts/setup. Every step checks first and does work only when something is missing or has
# changed, so a second run of setup takes about a second.

BLDC_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BLDC_VENV="${BLDC_ROOT}/.venv"
BLDC_BUILD_DIR="${BLDC_ROOT}/build"
BLDC_REQUIREMENTS="${BLDC_ROOT}/requirements.txt"
BLDC_BUILD_TYPE="RelWithDebInfo"

# Debian packages the build, the tests and the tools need. liblcm is NOT here: LCM 1.5.3 comes
# from PyPI into .venv (Debian's 1.3.1 is too old). libglib2.0-0 is what the wheel's liblcm and
# lcm-gen link against; default-jre (with the X11 AWT) runs lcm-spy and lcm-logplayer-gui.
BLDC_APT_PACKAGES=(
  cmake ninja-build g++
  libeigen3-dev libsundials-dev libgtest-dev libbenchmark-dev libcli11-dev libfmt-dev
  libtomlplusplus-dev nlohmann-json3-dev
  python3-venv libglib2.0-0 rt-tests default-jre-headless iproute2
  # the Java LCM types jar (javac, jar) for lcm-spy; the spy test runs it under Xvfb, clicks it
  # with xdotool and takes screenshots with ImageMagick's import; xvfb-run needs xauth
  default-jdk-headless default-jre xvfb xauth xdotool imagemagick
  # scripts/vmrun (SocketCAN tests in a qemu VM; installed --no-install-recommends like the rest)
  qemu-system-x86 busybox-static cpio can-utils kmod
  # scripts/lint (clang-format; clang-tidy 22 from bookworm-security, BLDC_CLANG_TIDY: its
  # analyser takes a third less time than 14's and its checks are newer) and scripts/fuzz
  # (clang with libFuzzer and the sanitizer runtimes; libomp-dev because SUNDIALS' CMake
  # config wants OpenMP for clang too)
  clang clang-format clang-tidy-22 libclang-rt-14-dev libomp-dev
  # bldc-ctl watch's test drives it in a terminal multiplexer and captures its screen
  tmux
  # compiler cache of every build tree (bldc_ccache_args): a repeat run on the same machine
  # recompiles only what changed
  ccache
  # firmware/inverter for a Cortex-M4F: the cross compiler with newlib's libc (memset), and
  # the emulated Cortex-M (mps2-an386) its tests run on under semihosting
  gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm
)

# The clang-tidy scripts/lint runs (one of BLDC_APT_PACKAGES).
BLDC_CLANG_TIDY=clang-tidy-22

bldc_log() { printf '[%s] %s\n' "${BLDC_LOG_TAG:-setup}" "$*" >&2; }
bldc_die() {
  printf '[%s] error: %s\n' "${BLDC_LOG_TAG:-setup}" "$*" >&2
  exit 1
}
# Bad input (an unknown option, a missing or malformed value): one line naming it, exit 2.
bldc_usage_die() {
  printf '[%s] error: %s\n' "${BLDC_LOG_TAG:-setup}" "$*" >&2
  exit 2
}
# The value of option $1 ($2), or exit 2 naming the option when it is missing: in
#   x="$(bldc_value "$1" "${2-}")"   (set -e ends the script with the subshell's status).
bldc_value() {
  [[ $# -ge 2 && -n $2 ]] || bldc_usage_die "$1 needs a value"
  printf '%s\n' "$2"
}

# Seconds since an EPOCHREALTIME reading, with one decimal.
bldc_elapsed() { awk -v a="$1" -v b="${EPOCHREALTIME}" 'BEGIN { printf "%.1f", b - a }'; }

# Runs a command as root: directly when we are root, through sudo otherwise.
bldc_as_root() {
  if [[ ${EUID} -eq 0 ]]; then
    "$@"
  elif command -v sudo >/dev/null 2>&1; then
    sudo "$@"
  else
    bldc_die "need root to run '$*': run as root or install sudo"
  fi
}

# Installs the Debian packages of BLDC_APT_PACKAGES that are not installed yet (one dpkg-query
# call when nothing is missing; apt-get update once, then one install, when something is).
bldc_ensure_apt_packages() {
  if ! command -v dpkg-query >/dev/null 2>&1; then
    bldc_log "no dpkg-query (not Debian?): skipping the package check; install by hand: ${BLDC_APT_PACKAGES[*]}"
    return 0
  fi
  local -A installed=()
  local name status
  # One line per known package; unknown names only print to stderr, so they count as missing.
  while read -r name status; do
    [[ ${status} == ii ]] && installed[${name}]=1
  done < <(dpkg-query -W -f='${Package} ${db:Status-Abbrev}\n' "${BLDC_APT_PACKAGES[@]}" \
             2>/dev/null || true)
  local missing=() pkg
  for pkg in "${BLDC_APT_PACKAGES[@]}"; do
    [[ -n ${installed[${pkg}]:-} ]] || missing+=("${pkg}")
  done
  if [[ ${#missing[@]} -eq 0 ]]; then
    return 0
  fi
  local start="${EPOCHREALTIME}"
  bldc_log "installing Debian packages: ${missing[*]}"
  bldc_as_root env DEBIAN_FRONTEND=noninteractive apt-get update -qq >&2 ||
    bldc_die "apt-get update failed"
  bldc_as_root env DEBIAN_FRONTEND=noninteractive \
    apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2 ||
    bldc_die "apt-get install failed for: ${missing[*]}"
  bldc_log "Debian packages installed in $(bldc_elapsed "${start}") s"
}

# The interpreter the venv is made from: Debian's, which every machine of this kind has, rather
# than whatever python3 comes first on PATH (pyenv's shim, say, which CI may not have).
bldc_base_python() {
  if [[ -x /usr/bin/python3 ]]; then
    printf '%s\n' /usr/bin/python3
  elif command -v python3 >/dev/null 2>&1; then
    command -v python3
  else
    bldc_die "no python3 found: install the Debian package python3"
  fi
}

# The venv's site-packages directory (the CMake prefix that holds lib/lcm/cmake/lcmConfig.cmake).
bldc_site_packages() {
  local dirs=("${BLDC_VENV}"/lib/python3*/site-packages)
  if [[ ${#dirs[@]} -ne 1 || ! -d ${dirs[0]} ]]; then
    bldc_die "expected exactly one ${BLDC_VENV}/lib/python3*/site-packages, found: ${dirs[*]}"
  fi
  printf '%s\n' "${dirs[0]}"
}

# Creates .venv if it is missing or broken, and pip-installs requirements.txt whenever it (or the
# venv's Python) changed since the last successful install.
bldc_ensure_venv() {
  if [[ ! -x ${BLDC_VENV}/bin/python || ! -f ${BLDC_VENV}/pyvenv.cfg ]]; then
    local base
    base="$(bldc_base_python)"
    bldc_log "creating .venv with ${base} ($("${base}" --version 2>&1))"
    rm -rf "${BLDC_VENV}"
    "${base}" -m venv "${BLDC_VENV}" ||
      bldc_die "python3 -m venv failed (is the Debian package python3-venv installed?)"
  fi
  local stamp="${BLDC_VENV}/.bldc-requirements.sha256" want have=""
  want="$(cat "${BLDC_REQUIREMENTS}" "${BLDC_VENV}/pyvenv.cfg" | sha256sum | cut -d' ' -f1)"
  [[ -f ${stamp} ]] && have="$(<"${stamp}")"
  if [[ ${want} != "${have}" ]]; then
    local start="${EPOCHREALTIME}"
    bldc_log "pip installing requirements.txt into .venv"
    rm -f "${stamp}"
    "${BLDC_VENV}/bin/python" -m pip install --disable-pip-version-check --no-input -q \
      -r "${BLDC_REQUIREMENTS}" >&2 || bldc_die "pip install -r requirements.txt failed"
    printf '%s\n' "${want}" >"${stamp}"
    bldc_log "Python requirements installed in $(bldc_elapsed "${start}") s"
  fi
  local site
  site="$(bldc_site_packages)"
  [[ -f ${site}/lib/lcm/cmake/lcmConfig.cmake ]] ||
    bldc_die "${site}/lib/lcm/cmake/lcmConfig.cmake is missing: is lcm==1.5.3 in requirements.txt?"
}

# The compiler cache, outside the clone so that every clone and CI run on this machine shares
# it: prints the CMake option that makes a build tree compile through ccache (nothing when
# BLDC_CCACHE=0 or ccache is missing: then the option that clears it), its settings in the launcher itself so that a plain
# `cmake --build` uses them too. Depend mode: no preprocessor run on a miss, so a cold build
# costs next to nothing extra; BASEDIR + NOHASHDIR: two clones of the tree share entries.
bldc_ccache_args() {  # bldc_ccache_args [LANG]: LANG is CXX (the default) or C
  local lang="${1:-CXX}"
  if [[ ${BLDC_CCACHE:-1} == 0 ]] || ! command -v ccache >/dev/null 2>&1; then
    printf '%s\n' "-DCMAKE_${lang}_COMPILER_LAUNCHER="
    return 0
  fi
  local dir="${BLDC_CCACHE_DIR:-${XDG_CACHE_HOME:-${HOME}/.cache}/bldc/ccache}"
  printf '%s\n' "-DCMAKE_${lang}_COMPILER_LAUNCHER=env;CCACHE_DIR=${dir};CCACHE_BASEDIR=${BLDC_ROOT};CCACHE_NOHASHDIR=1;CCACHE_DEPEND=1;CCACHE_MAXSIZE=5G;ccache"
}

# Configures build/ with Ninja when it has never been configured or when the configure options
# changed (CI=true toggles BLDC_WERROR and -g1; BLDC_CMAKE_ARGS adds options). Later edits to any
# CMakeLists.txt are picked up by Ninja's own re-run of CMake during the build.
bldc_ensure_configured() {
  local site werror=OFF debug_info=""
  site="$(bldc_site_packages)"
  # CI: warnings are errors, and line tables only (-g1, as the sanitizer presets): a third
  # less compile time than -g, backtraces still name file and line.
  if [[ ${CI:-} == true ]]; then
    werror=ON
    debug_info="-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -g1 -DNDEBUG"
  fi
  local args=(
    -S "${BLDC_ROOT}" -B "${BLDC_BUILD_DIR}" -G Ninja
    "-DCMAKE_BUILD_TYPE=${BLDC_BUILD_TYPE}"
    "-DCMAKE_PREFIX_PATH=${site}"
    "-Dlcm_DIR=${site}/lib/lcm/cmake"
    "-DBLDC_WERROR=${werror}"
  )
  [[ -n ${debug_info} ]] && args+=("${debug_info}")
  args+=("$(bldc_ccache_args)" "$(bldc_ccache_args C)")
  # Word splitting is intended: BLDC_CMAKE_ARGS is a space-separated list of -D options.
  # shellcheck disable=SC2206
  [[ -n ${BLDC_CMAKE_ARGS:-} ]] && args+=(${BLDC_CMAKE_ARGS})

  local cache="${BLDC_BUILD_DIR}/CMakeCache.txt"
  if [[ -f ${cache} ]] && ! grep -qx 'CMAKE_GENERATOR:INTERNAL=Ninja' "${cache}"; then
    bldc_die "build/ was configured with another generator than Ninja: remove build/ and re-run"
  fi
  local stamp="${BLDC_BUILD_DIR}/.bldc-configure.sha256" want have=""
  want="$(printf '%s\n' "${args[@]}" | sha256sum | cut -d' ' -f1)"
  [[ -f ${stamp} ]] && have="$(<"${stamp}")"
  if [[ ${want} == "${have}" && -f ${cache} && -f ${BLDC_BUILD_DIR}/build.ninja ]]; then
    return 0
  fi
  local start="${EPOCHREALTIME}"
  bldc_log "configuring build/ (${BLDC_BUILD_TYPE}, BLDC_WERROR=${werror})"
  rm -f "${stamp}"
  cmake "${args[@]}" >&2 || bldc_die "CMake configure failed (see above)"
  printf '%s\n' "${want}" >"${stamp}"
  bldc_log "configured in $(bldc_elapsed "${start}") s"
}

# Builds build/ incrementally; all output goes to stderr so that callers keep stdout clean.
bldc_build() {
  local start="${EPOCHREALTIME}"
  cmake --build "${BLDC_BUILD_DIR}" >&2 || bldc_die "build failed (see above)"
  bldc_log "build up to date ($(bldc_elapsed "${start}") s)"
}

# Runs scripts/setup; used by the other scripts before they do their own work. BLDC_NO_SETUP=1
# uses the build as it is (the scripts' own tests, which must not reconfigure the tree they run in).
bldc_run_setup() {
  [[ ${BLDC_NO_SETUP:-0} == 1 ]] && return 0
  "${BLDC_ROOT}/scripts/setup" || exit $?
}

# The LCM URL the programs use by default: lcm.url of the configuration, as bldc-drive
# --print-config prints it, so that the scripts never restate it. Needs the build.
bldc_default_lcm_url() {
  local drive="${BLDC_BUILD_DIR}/src/server/bldc-drive" url
  [[ -x ${drive} ]] || bldc_die "${drive} is not built: run scripts/setup"
  url="$("${drive}" --print-config | sed -n '/^\[lcm\]/,/^\[/s/^url = "\([^"]*\)".*/\1/p')"
  [[ -n ${url} ]] || bldc_die "bldc-drive --print-config printed no [lcm] url"
  printf '%s\n' "${url}"
}

# Checks a program's flags as a run would (PROGRAM --check-config ARGS...) and, when it refuses
# them, exits 2 with its first line: bad input is reported before anything is started.
bldc_check_flags() {
  local out
  if ! out="$("$@" --check-config 2>&1)"; then
    bldc_usage_die "$(printf '%s\n' "${out}" | head -n 1)"
  fi
}
