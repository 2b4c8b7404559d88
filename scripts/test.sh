#!/usr/bin/env bash
# Runs every test of depthrelief, on a fresh Debian machine too.
#
# The GPU tests (renderer, viewer) run on lavapipe, Mesa's software Vulkan driver, from the
# Debian package mesa-vulkan-drivers. Where it is missing this script installs it when it can
# (root with apt-get) and otherwise stops with the exact command to run.
set -euo pipefail
cd "$(dirname "$0")/.."

have_lavapipe() {
    compgen -G "/usr/share/vulkan/icd.d/lvp_icd*.json" >/dev/null
}

if ! have_lavapipe; then
    if [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null; then
        echo "test.sh: installing lavapipe (mesa-vulkan-drivers) for the GPU tests" >&2
        export DEBIAN_FRONTEND=noninteractive
        apt-get update -qq
        apt-get install -y -qq mesa-vulkan-drivers >/dev/null
    else
        echo "test.sh: the GPU tests need lavapipe; install it with:" >&2
        echo "    sudo apt-get install -y mesa-vulkan-drivers" >&2
        exit 1
    fi
fi

# One workspace, the Bevy plugin included (its headless GPU test renders through Bevy on
# lavapipe, no window needed).
cargo test --workspace --release "$@"
