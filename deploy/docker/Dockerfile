# Kairos container image: every kairos-* tool and fast-discovery-server, on
# Debian 12, Debian packages only, running as the non-root user kairos
# (uid 10001). Two targets from one file:
#
#   image     the full build from source (what a user outside runs):
#               podman build -f deploy/docker/Dockerfile --target image -t kairos:latest .
#             (docker build works the same way)
#   prebuilt  the binaries already built on a Debian 12 host, in the same
#             runtime stage (what the tests use); its context is a directory
#             holding bin/kairos-* and deploy/{scenarios,dds}:
#               bash deploy/containers.sh build --fast
#
# Base images are build arguments (no registry is needed: deploy/containers.sh
# base makes both by debootstrap). Security artifacts are mounted at
# /kairos/security; their keys must be readable by uid 10001.
ARG BUILD_BASE=debian:12
ARG RUNTIME_BASE=debian:12-slim

FROM ${BUILD_BASE} AS build
RUN apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
      build-essential cmake pkg-config libeigen3-dev libspdlog-dev libfmt-dev libyaml-cpp-dev libcli11-dev \
      nlohmann-json3-dev libfastrtps-dev libfastcdr-dev fastddsgen default-jre-headless libssl-dev libsqlite3-dev \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
RUN cmake -S . -B /build -DCMAKE_BUILD_TYPE=Release -DKAIROS_BUILD_TESTS=OFF -DKAIROS_BUILD_BENCH=OFF \
    && cmake --build /build -j"$(nproc)" --target kairos-plant kairos-leader kairos-attacker kairos-agent \
         kairos-launch kairos-echo kairos-intruder kairos-sim kairos-design kairos-record kairos-replay

# The runtime libraries and the user; /runs belongs to it, so a named volume
# mounted there starts writable by it (podman and Docker copy the ownership up).
FROM ${RUNTIME_BASE} AS runtime
RUN apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
      libfastrtps2.9 libfastcdr1 libyaml-cpp0.7 libspdlog1.10 libfmt9 libssl3 libsqlite3-0 openssl fastdds-tools \
      iproute2 procps python3 \
    && rm -rf /var/lib/apt/lists/* \
    && useradd --create-home --uid 10001 kairos \
    && mkdir -p /kairos/scenario /kairos/dds /kairos/security /runs && chown kairos /runs
# The tools look for deploy/dds/ relative to the source tree; in the image the profiles are here.
ENV KAIROS_DDS_PROFILES=/kairos/dds-profiles
WORKDIR /runs

FROM runtime AS image
COPY --from=build /build/bin/ /usr/local/bin/
COPY deploy/scenarios/ /kairos/scenarios/
COPY deploy/dds/ /kairos/dds-profiles/
USER kairos
CMD ["kairos-launch", "--help"]

FROM runtime AS prebuilt
COPY bin/ /usr/local/bin/
COPY deploy/scenarios/ /kairos/scenarios/
COPY deploy/dds/ /kairos/dds-profiles/
USER kairos
CMD ["kairos-launch", "--help"]
