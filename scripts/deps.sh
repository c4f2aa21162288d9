#!/usr/bin/env bash
# Installs what building Baton needs beyond a Rust toolchain, when it is missing: the MIP
# baseline (crate baton-mip, on by default in the `baton` command) builds the HiGHS solver from
# source, which needs cmake, a C++ compiler and libclang (for its bindings). Uses apt-get when run
# as root; otherwise says what to install. Called by scripts/test, scripts/demo and .ci/run.
set -euo pipefail
missing=()
command -v cmake >/dev/null 2>&1 || missing+=(cmake)
command -v g++ >/dev/null 2>&1 || missing+=(g++)
# libclang itself (libclang.so or libclang-NN.so), not libclang-cpp, which bindgen cannot load.
if ! compgen -G '/usr/lib/llvm-*/lib/libclang.so*' >/dev/null && ! compgen -G '/usr/lib/*/libclang-[0-9]*.so*' >/dev/null \
    && ! compgen -G '/usr/lib/*/libclang.so*' >/dev/null; then
    missing+=(libclang-dev)
fi
if [ ${#missing[@]} -gt 0 ]; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
        echo "== installing ${missing[*]} (for the HiGHS solver of baton-mip)"
        export DEBIAN_FRONTEND=noninteractive
        apt-get update -qq
        apt-get install -y -qq "${missing[@]}" </dev/null >/dev/null
    else
        echo "scripts/deps.sh: missing ${missing[*]}; install them (sudo apt-get install ${missing[*]})," \
            "or build without the MIP baseline: cargo build -p baton-cli --no-default-features" >&2
        exit 1
    fi
fi
# Installs Debian package $1 when command $2 is missing (or, for mosquitto, its /usr/sbin binary):
# tools the tests need ($3 says which) and the build does not, so when it cannot be installed this
# says so and goes on.
test_tool() {
    local pkg=$1 cmd=$2 why=$3
    if command -v "$cmd" >/dev/null 2>&1 || [ -x "/usr/sbin/$cmd" ]; then
        return 0
    fi
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
        echo "== installing $pkg ($why)"
        export DEBIAN_FRONTEND=noninteractive
        apt-get update -qq
        apt-get install -y -qq "$pkg" </dev/null >/dev/null
    else
        echo "scripts/deps.sh: $pkg is missing; $why needs it (sudo apt-get install $pkg)" >&2
    fi
}
# Mosquitto (Debian's `mosquitto`, /usr/sbin/mosquitto), the MQTT broker of the VDA 5050 tests,
# which start their own on a free loopback port: only installed here, never started.
test_tool mosquitto mosquitto "the MQTT broker of the VDA 5050 tests"
# OpenSSL's command line, with which the VDA 5050 TLS test makes its own CA and broker certificate.
test_tool openssl openssl "the VDA 5050 TLS test's certificates"
