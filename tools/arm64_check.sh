#!/usr/bin/env bash
# Build hll and run its tests in an arm64 Debian Bookworm root under qemu
# user-mode emulation: the Raspberry Pi's platform (arm64, Python 3.11),
# checked on an x86-64 machine.  Not part of CI; see docs/arm64.md.
#
# Usage (as root, on a Debian/Ubuntu x86-64 host):
#   apt-get install -y debootstrap qemu-user-static binfmt-support
#   tools/arm64_check.sh [options] [REPO]
#
#   REPO               the hll checkout to test (default: this script's repo);
#                      its committed HEAD is tested (`git archive HEAD`)
#   --root DIR         the arm64 root (default: /work/arm64-root); created by
#                      debootstrap on the first run, reused afterwards
#   --mirror URL       Debian mirror (default: from /etc/apt/sources.list(.d),
#                      else http://deb.debian.org/debian)
#   --ca-bundle FILE   CA bundle for pip inside the root (default: $PIP_CERT
#                      if set); for hosts behind a TLS-intercepting proxy
#   --logs DIR         logs (default: /tmp/arm64/logs)
#   --tests "ARGS"     pytest arguments (default: the whole suite, "tests")
#   --subset           the core subset instead of the whole suite (core, NDT,
#                      matching, chaos, GSA kernel)
#   --fresh            delete the root first and bootstrap again
#
# Phases, each timed: bootstrap (debootstrap --foreign + second stage under
# qemu-aarch64-static), wheel (pip builds hll: Cython compiles _core/_fovis
# under emulation), install (the wheel + [test] extras from PyPI's aarch64
# wheels), check (`hll.backend()` must be "cython", machine "aarch64"),
# tests (pytest).  Exit status: 0 if everything passed; 1 bad usage or
# host; 2 bootstrap; 3 wheel; 4 install; 5 check; 6 tests failed.  A summary
# of the phases and their times is printed either way.
set -euo pipefail

SUITE=bookworm
PACKAGES=python3,python3-venv,python3-dev,python3-pip,build-essential,ca-certificates
SUBSET="tests/test_core.py tests/test_ndt.py tests/test_match.py tests/test_chaos.py tests/test_gsa_kernel.py"

ROOT=/work/arm64-root
MIRROR=
CA_BUNDLE=${PIP_CERT:-}
LOGS=/tmp/arm64/logs
TESTS=tests
FRESH=0
REPO=

die() { echo "arm64_check: error: $*" >&2; exit 1; }
say() { echo "arm64_check: $*"; }

while [ $# -gt 0 ]; do
    case "$1" in
        --root) ROOT=${2:?--root needs a directory}; shift 2 ;;
        --mirror) MIRROR=${2:?--mirror needs a URL}; shift 2 ;;
        --ca-bundle) CA_BUNDLE=${2:?--ca-bundle needs a file}; shift 2 ;;
        --logs) LOGS=${2:?--logs needs a directory}; shift 2 ;;
        --tests) TESTS=${2:?--tests needs pytest arguments}; shift 2 ;;
        --subset) TESTS=$SUBSET; shift ;;
        --fresh) FRESH=1; shift ;;
        -h|--help) sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "$0"; exit 0 ;;
        -*) die "unknown option $1 (see --help)" ;;
        *) [ -z "$REPO" ] || die "only one REPO argument"; REPO=$1; shift ;;
    esac
done

# --- preconditions -----------------------------------------------------------
[ "$(id -u)" -eq 0 ] || die "must run as root (debootstrap, chroot, mount)"
[ "$(uname -s)" = Linux ] || die "needs Linux (chroot + qemu user-mode)"
for tool in debootstrap chroot git tar mount umount; do
    command -v "$tool" >/dev/null ||
        die "$tool not found: apt-get install -y debootstrap qemu-user-static binfmt-support"
done
QEMU=$(command -v qemu-aarch64-static || true)
[ -n "$QEMU" ] || die "qemu-aarch64-static not found: apt-get install -y qemu-user-static"

if [ -z "$REPO" ]; then
    REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")" && git rev-parse --show-toplevel) ||
        die "the script is not inside a git checkout: pass the hll repository as REPO"
fi
REPO=$(cd "$REPO" && git rev-parse --show-toplevel) || die "$REPO is not a git checkout"
if [ ! -f "$REPO/setup.py" ] || [ ! -f "$REPO/hll/_core.pyx" ]; then
    die "$REPO does not look like hll (no setup.py / hll/_core.pyx)"
fi
COMMIT=$(git -C "$REPO" rev-parse --short HEAD)
if [ -n "$(git -C "$REPO" status --porcelain --untracked-files=no)" ]; then
    say "warning: $REPO has uncommitted changes; testing the committed HEAD $COMMIT only"
fi
if [ -n "$CA_BUNDLE" ] && [ ! -r "$CA_BUNDLE" ]; then
    die "CA bundle $CA_BUNDLE not readable"
fi

if [ -z "$MIRROR" ]; then
    # first Debian main-archive URI (not -security) in the host's apt sources
    MIRROR=$(cat /etc/apt/sources.list /etc/apt/sources.list.d/*.list \
                 /etc/apt/sources.list.d/*.sources 2>/dev/null |
             grep -v '^[[:space:]]*#' |
             grep -oE '(https?|ftp)://[^[:space:]]+' |
             grep -E '/debian/?$' | head -n1 || true)
    MIRROR=${MIRROR:-http://deb.debian.org/debian}
fi

mkdir -p "$LOGS"
T0=$(date +%s)
declare -A SECS=()
declare -A STATE=()
PHASES=()

# --- mounts, cleaned up on any exit -------------------------------------------
MOUNTED=()
cleanup() {
    local i
    for ((i = ${#MOUNTED[@]} - 1; i >= 0; i--)); do
        umount "${MOUNTED[$i]}" 2>/dev/null || umount -l "${MOUNTED[$i]}" 2>/dev/null ||
            echo "arm64_check: warning: could not unmount ${MOUNTED[$i]}" >&2
    done
    MOUNTED=()
}
trap cleanup EXIT
trap 'echo "arm64_check: interrupted" >&2; exit 130' INT TERM

mount_in_root() {  # mount_in_root TARGET mount-args...
    local target=$ROOT$1; shift
    mountpoint -q "$target" && return 0
    mkdir -p "$target"
    mount "$@" "$target" || die "could not mount $target ($*)"
    MOUNTED+=("$target")
}

in_root() {  # run a command in the root, with a clean environment
    chroot "$ROOT" /usr/bin/env -i HOME=/root LANG=C.UTF-8 \
        PATH=/opt/hll-venv/bin:/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
        PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_DEFAULT_TIMEOUT=180 PIP_NO_INPUT=1 \
        ${PIP_CERT_IN_ROOT:+PIP_CERT=$PIP_CERT_IN_ROOT} \
        "$@"
}

phase() {  # phase NAME LOGFILE command...: run, log, time; stop on failure
    local name=$1 log=$2 t rc; shift 2  # called as `phase ... || ...`: no errexit inside
    PHASES+=("$name")
    say "[$name] started $(date -u +%H:%M:%S) UTC, log: $log"
    t=$(date +%s)
    rc=0
    "$@" 2>&1 | tee "$log" || rc=$?  # pipefail: the command's status (tee's if it failed)
    SECS[$name]=$(($(date +%s) - t))
    if [ "$rc" -eq 0 ]; then STATE[$name]=ok; else STATE[$name]="FAILED (exit $rc)"; fi
    say "[$name] ${STATE[$name]} in ${SECS[$name]} s"
    return "$rc"
}

summary() {
    local name
    echo
    echo "=== arm64_check summary: hll $COMMIT, root $ROOT ==="
    for name in "${PHASES[@]}"; do
        printf '  %-10s %6s s  %s\n' "$name" "${SECS[$name]}" "${STATE[$name]}"
    done
    [ -n "${CHECK_LINE:-}" ] && echo "  backend/machine: $CHECK_LINE"
    [ -n "${TEST_LINE:-}" ] && echo "  pytest: $TEST_LINE"
    echo "  total      $(($(date +%s) - T0)) s; logs in $LOGS"
}

fail() {  # fail RC MESSAGE: summary, explanation, exit
    local rc=$1; shift
    summary
    echo "arm64_check: error: $*" >&2
    exit "$rc"
}

# --- 1. bootstrap ----------------------------------------------------------------
check_emulation() {
    # binfmt_misc lets the kernel run every aarch64 ELF file through qemu.
    # Without it a chroot cannot work: `chroot ROOT qemu-aarch64-static
    # /bin/sh` starts one emulated process, but every exec it makes (dpkg,
    # gcc, pip's subprocesses) would be a native exec of an arm64 binary.
    if [ -r /proc/sys/fs/binfmt_misc/qemu-aarch64 ] &&
        grep -q enabled /proc/sys/fs/binfmt_misc/qemu-aarch64; then
        return 0
    fi
    if [ ! -e /proc/sys/fs/binfmt_misc/status ]; then
        mount -t binfmt_misc binfmt_misc /proc/sys/fs/binfmt_misc 2>/dev/null || true
    fi
    if command -v update-binfmts >/dev/null; then
        update-binfmts --enable qemu-aarch64 2>/dev/null || true
    fi
    if [ -r /proc/sys/fs/binfmt_misc/qemu-aarch64 ] &&
        grep -q enabled /proc/sys/fs/binfmt_misc/qemu-aarch64; then
        return 0
    fi
    die "no binfmt_misc registration for aarch64 (/proc/sys/fs/binfmt_misc/qemu-aarch64):
  the kernel cannot run arm64 programs through qemu, so nothing inside the
  root can start (a chroot needs every exec, not only the first, emulated).
  Try: mount -t binfmt_misc binfmt_misc /proc/sys/fs/binfmt_misc &&
       update-binfmts --enable qemu-aarch64
  (in a container this needs the host to register it, with the F flag)."
}

bootstrap() {
    say "debootstrap $SUITE arm64 from $MIRROR into $ROOT"
    if [ ! -x "$ROOT/debootstrap/debootstrap" ]; then
        debootstrap --arch=arm64 --foreign --variant=minbase \
            --include="$PACKAGES" "$SUITE" "$ROOT" "$MIRROR" ||
            { echo "first stage failed: is $MIRROR reachable, is there disk space?"; return 1; }
    fi
    # the static emulator inside the root too: needed if the binfmt entry
    # was registered without the F (fix-binary) flag
    install -m 0755 "$QEMU" "$ROOT/usr/bin/qemu-aarch64-static"
    in_root /bin/true ||
        { echo "cannot execute arm64 binaries in $ROOT (qemu/binfmt)"; return 1; }
    chroot "$ROOT" /debootstrap/debootstrap --second-stage ||
        { echo "second stage failed: see $ROOT/debootstrap/debootstrap.log"; return 1; }
    touch "$ROOT/.hll-bootstrap-done"
}

check_emulation
if [ "$FRESH" = 1 ] && [ -e "$ROOT" ]; then
    say "--fresh: removing $ROOT"
    for m in dev/pts dev sys proc; do umount "$ROOT/$m" 2>/dev/null || true; done
    rm -rf --one-file-system "$ROOT"
fi
if [ -f "$ROOT/.hll-bootstrap-done" ]; then
    say "reusing the arm64 root $ROOT (--fresh to rebuild it)"
else
    mkdir -p "$ROOT"
    phase bootstrap "$LOGS/bootstrap.log" bootstrap ||
        fail 2 "bootstrapping the arm64 root failed (log $LOGS/bootstrap.log)"
fi

mount_in_root /proc -t proc proc
mount_in_root /sys -t sysfs sysfs
mount_in_root /dev --bind /dev
mount_in_root /dev/pts --bind /dev/pts
cp -L /etc/resolv.conf "$ROOT/etc/resolv.conf" 2>/dev/null || true
PIP_CERT_IN_ROOT=
if [ -n "$CA_BUNDLE" ]; then
    cp -L "$CA_BUNDLE" "$ROOT/etc/hll-check-ca.crt"
    PIP_CERT_IN_ROOT=/etc/hll-check-ca.crt
fi
[ "$(in_root uname -m)" = aarch64 ] || fail 2 "the root does not run as aarch64"
PYVER=$(in_root python3 -c 'import sys; print(sys.version.split()[0])') ||
    fail 2 "python3 does not run in the root"
# shellcheck disable=SC2016  # $PRETTY_NAME expands inside the root
say "root: $(in_root uname -m), Python $PYVER, $(in_root sh -c '. /etc/os-release; echo "$PRETTY_NAME"')"

# --- 2. sources, venv, wheel ------------------------------------------------------
rm -rf "$ROOT/opt/hll-src" "$ROOT/opt/hll-test" "$ROOT/opt/wheelhouse"
mkdir -p "$ROOT/opt/hll-src" "$ROOT/opt/hll-test" "$ROOT/opt/wheelhouse"
git -C "$REPO" archive HEAD | tar -x -C "$ROOT/opt/hll-src"
# tests run from a directory without hll/, so that `import hll` is the
# installed, compiled package and not the source tree (tools/golden.py: the
# golden test loads it; without an aarch64 folder of golden files it skips)
git -C "$REPO" archive HEAD tests tools/golden.py pyproject.toml | tar -x -C "$ROOT/opt/hll-test"

build_wheel() {
    in_root python3 -m venv --clear /opt/hll-venv &&
        in_root pip wheel --no-deps --no-cache-dir -w /opt/wheelhouse /opt/hll-src &&
        ls "$ROOT"/opt/wheelhouse/hll-*.whl
}
phase wheel "$LOGS/wheel.log" build_wheel ||
    fail 3 "building the hll wheel failed (Cython/compiler, log $LOGS/wheel.log)"
WHEEL=/opt/wheelhouse/$(basename "$(ls "$ROOT"/opt/wheelhouse/hll-*.whl)")

phase install "$LOGS/install.log" in_root pip install "${WHEEL}[test]" ||
    fail 4 "installing the wheel and its dependencies failed (PyPI reachable? aarch64 wheels? log $LOGS/install.log)"

# --- 3. the backend check ---------------------------------------------------------
check() {
    (cd / && in_root sh -c 'cd /opt/hll-test && python -c "import hll, platform; print(hll.backend(), platform.machine())"') |
        tee "$LOGS/check.out"
    [ "$(tail -n1 "$LOGS/check.out")" = "cython aarch64" ] ||
        { echo "expected 'cython aarch64'"; return 1; }
}
rc=0
phase check "$LOGS/check.log" check || rc=$?
CHECK_LINE=$(tail -n1 "$LOGS/check.out" 2>/dev/null || true)
[ $rc -eq 0 ] || fail 5 "hll does not import with its compiled backend on aarch64 (got: ${CHECK_LINE:-nothing})"

# --- 4. tests ------------------------------------------------------------------------
# shellcheck disable=SC2086  # TESTS is a list of pytest arguments
run_tests() {
    in_root sh -c "cd /opt/hll-test && exec pytest -q -p no:cacheprovider --durations=25 \
        --junitxml=/opt/hll-test/junit.xml $TESTS"
}
rc=0
phase tests "$LOGS/tests.log" run_tests || rc=$?
cp "$ROOT/opt/hll-test/junit.xml" "$LOGS/junit.xml" 2>/dev/null || true
TEST_LINE=$(grep -E '^=* *[0-9]+ (passed|failed|error)|^=+ .*(passed|failed|error).* in ' "$LOGS/tests.log" |
            tail -n1 | sed -E 's/^=+ //; s/ =+$//' || true)
[ $rc -eq 0 ] || fail 6 "tests failed under arm64 emulation (pytest exit $rc, log $LOGS/tests.log)"

summary
say "OK: hll $COMMIT builds and passes its tests on arm64 ($PYVER)"
