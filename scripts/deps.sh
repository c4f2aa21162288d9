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
# Mosquitto (Debian's `mosquitto`, /usr/sbin/mosquitto), the MQTT broker of the VDA 5050 tests,
# which start their own on a free loopback port: only installed here, never started. Not needed to
# build, so when it cannot be installed this says so and goes on.
if ! command -v mosquitto >/dev/null 2>&1 && [ ! -x /usr/sbin/mosquitto ]; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
        echo "== installing mosquitto (the MQTT broker of the VDA 5050 tests)"
        export DEBIAN_FRONTEND=noninteractive
        apt-get update -qq
        apt-get install -y -qq mosquitto </dev/null >/dev/null
    else
        echo "scripts/deps.sh: mosquitto is missing; the VDA 5050 tests need it (sudo apt-get install mosquitto)" >&2
    fi
fi
# OpenSSL's command line, with which the VDA 5050 TLS test makes its own CA and broker
# certificate. Not needed to build.
if ! command -v openssl >/dev/null 2>&1; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
        echo "== installing openssl (the VDA 5050 TLS test's certificates)"
        export DEBIAN_FRONTEND=noninteractive
        apt-get update -qq
        apt-get install -y -qq openssl </dev/null >/dev/null
    else
        echo "scripts/deps.sh: openssl is missing; the VDA 5050 TLS test needs it (sudo apt-get install openssl)" >&2
    fi
fi
