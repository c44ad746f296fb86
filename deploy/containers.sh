#!/usr/bin/env bash
# Kairos in containers, with podman (no Docker engine or image registry is
# needed): one command to prepare, build, run and test deployments.
#
#   bash deploy/containers.sh setup             podman, podman-compose, runc, debootstrap, catatonit, netavark,
#                                               aardvark-dns (idempotent); the project's containers.conf
#   bash deploy/containers.sh base              the Debian 12 base images, made by debootstrap once
#                                               (reused while podman has them)
#   bash deploy/containers.sh build [--fast [--bin DIR]] [--tag T]
#                                               the image kairos:latest (or T) from deploy/docker/Dockerfile:
#                                               the full build from source (~20 min), or --fast: the
#                                               binaries already built on this host (DIR, default build/bin)
#                                               in the same runtime stage (~1 min once the stage is cached)
#   bash deploy/containers.sh run  [RUN OPTIONS]   one deployment (compose unless --path k8s), results in --out
#   bash deploy/containers.sh test [RUN OPTIONS]   compose, then kube play (--path to choose one), each
#                                               saying whether its telemetry equals kairos-sim's
#
# RUN OPTIONS: --scenario FILE (default deploy/scenarios/paper-baseline.yaml), --scale S, --set KEY=VALUE
# (repeatable), --discovery multicast|server, --secure, --path compose|k8s|both (k8s: podman kube play
# of the emitted Kubernetes manifest; --k8s is the same), --out DIR (default runs/containers),
# --image T, --kill-agent I, --timeout SECONDS; run ... --help for all. See docs/deploy.md.
#
# Environment: CONTAINERS_CONF is set to deploy/docker/containers.conf unless already set (these VMs
# refuse crun's rlimits and the hybrid cgroup layout; runc with bounded ulimits works).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export CONTAINERS_CONF="${CONTAINERS_CONF:-$here/deploy/docker/containers.conf}"
MIRROR="${KAIROS_DEBIAN_MIRROR:-http://deb.debian.org/debian}"
SECURITY_MIRROR="${KAIROS_DEBIAN_SECURITY_MIRROR:-http://deb.debian.org/debian-security}"

say() { echo "containers: $*" >&2; }
die() { echo "containers: error: $*" >&2; exit 1; }

setup() {
  # iptables: netavark 1.4 sets up a bridge's firewall with the iptables
  # command, and Debian's netavark does not depend on it; without it no
  # container starts ("netavark: No such file or directory (os error 2)").
  local packages=(podman podman-compose runc debootstrap catatonit netavark aardvark-dns uidmap iptables) missing=()
  for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    [ "$(id -u)" -eq 0 ] || die "installing ${missing[*]} needs root"
    say "installing ${missing[*]}"
    DEBIAN_FRONTEND=noninteractive apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  fi
  [ -f "$CONTAINERS_CONF" ] || die "no containers.conf at $CONTAINERS_CONF"
}

# debian:12 and debian:12-slim: one minbase bookworm root filesystem, imported
# under both names (the Dockerfile's build and runtime bases).
base() {
  setup
  if podman image exists debian:12 && podman image exists debian:12-slim; then
    say "base images present (debian:12, debian:12-slim)"
    return
  fi
  local rootfs
  rootfs="$(mktemp -d /var/tmp/kairos-rootfs.XXXXXX)"
  trap 'rm -rf "$rootfs"; trap - RETURN' RETURN
  say "making debian:12 by debootstrap (minbase bookworm, ~3 min)"
  debootstrap --variant=minbase bookworm "$rootfs" "$MIRROR" >"$rootfs.log" 2>&1 ||
    { tail -20 "$rootfs.log" >&2; die "debootstrap failed (log above)"; }
  rm -f "$rootfs.log"
  cat >"$rootfs/etc/apt/sources.list" <<EOF
deb $MIRROR bookworm main
deb $MIRROR bookworm-updates main
deb $SECURITY_MIRROR bookworm-security main
EOF
  # Nothing of this host's identity stays in the image.
  rm -f "$rootfs/etc/resolv.conf" "$rootfs/etc/hostname"
  rm -rf "$rootfs"/var/cache/apt/archives/*.deb "$rootfs"/var/lib/apt/lists/*
  tar --numeric-owner -C "$rootfs" -c . | podman import --change 'CMD ["bash"]' - debian:12 >/dev/null
  podman tag debian:12 debian:12-slim
  say "made debian:12 and debian:12-slim ($(podman image inspect -f '{{.Size}}' debian:12 | awk '{printf "%.0f MB", $1/1e6}'))"
}

# The build's RUN steps (apt) use the host's network: a container's bridge
# did not reach this VM's resolver after a fresh podman setup (measured:
# "Temporary failure resolving deb.debian.org").
build() {
  local fast=0 bin="$here/build/bin" tag="kairos:latest"
  while [ $# -gt 0 ]; do
    case "$1" in
      --fast) fast=1 ;;
      --bin) bin="$2"; shift ;;
      --tag) tag="$2"; shift ;;
      *) die "build: unknown option $1 (expected --fast, --bin DIR, --tag T)" ;;
    esac
    shift
  done
  base
  local start=$SECONDS
  if [ $fast -eq 0 ]; then
    say "building $tag from source (the full multi-stage build)"
    podman build --network host -f "$here/deploy/docker/Dockerfile" --target image -t "$tag" "$here"
  else
    [ -x "$bin/kairos-plant" ] || die "no kairos-plant in $bin: build the project first (cmake --build build) or pass --bin DIR"
    local ctx
    ctx="$(mktemp -d /var/tmp/kairos-context.XXXXXX)"
    trap 'rm -rf "$ctx"; trap - RETURN' RETURN
    mkdir -p "$ctx/bin" "$ctx/deploy"
    for f in "$bin"/kairos-*; do [ -x "$f" ] && [ -f "$f" ] && cp "$f" "$ctx/bin/"; done
    cp -r "$here/deploy/scenarios" "$here/deploy/dds" "$ctx/deploy/"
    say "building $tag from the binaries in $bin (--fast)"
    podman build -q --network host -f "$here/deploy/docker/Dockerfile" --target prebuilt -t "$tag" "$ctx" >/dev/null
  fi
  say "built $tag in $((SECONDS - start)) s ($(podman image inspect -f '{{.Size}}' "$tag" | awk '{printf "%.0f MB", $1/1e6}'))"
}

usage() { awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; }
[ $# -ge 1 ] || { usage; exit 2; }
command="$1"
shift
case "$command" in
  setup) setup ;;
  base) base ;;
  build) build "$@" ;;
  run | test) setup; exec /usr/bin/python3 "$here/deploy/containers.py" "$command" "$@" ;;
  -h | --help | help) usage ;;
  *) die "unknown command '$command' (expected setup, base, build, run, test; --help)" ;;
esac
