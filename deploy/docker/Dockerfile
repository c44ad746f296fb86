# Kairos container image: every kairos-* tool and fast-discovery-server, on
# Debian 12, Debian packages only. Multi-stage: the build stage compiles and
# tests nothing but the build; the runtime stage carries the binaries, the
# scenarios and profiles, and the runtime libraries, and runs as a non-root
# user. Build from the repository root:
#   docker build -f deploy/docker/Dockerfile -t kairos:latest .
# (No Docker engine on the development machines: this file is not built in CI.)
# Security artifacts (kairos-launch --emit compose --secure) are mounted at
# /kairos/security; their keys must be readable by uid 10001.
FROM debian:12 AS build
RUN apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
      build-essential cmake pkg-config libeigen3-dev libspdlog-dev libfmt-dev libyaml-cpp-dev libcli11-dev \
      nlohmann-json3-dev libfastrtps-dev libfastcdr-dev fastddsgen default-jre-headless libssl-dev \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
RUN cmake -S . -B /build -DCMAKE_BUILD_TYPE=Release -DKAIROS_BUILD_TESTS=OFF -DKAIROS_BUILD_BENCH=OFF \
    && cmake --build /build -j"$(nproc)" --target kairos-plant kairos-leader kairos-attacker kairos-agent \
         kairos-launch kairos-echo kairos-intruder kairos-sim kairos-design

FROM debian:12-slim
RUN apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
      libfastrtps2.9 libfastcdr1 libyaml-cpp0.7 libspdlog1.10 libfmt9 libssl3 openssl fastdds-tools iproute2 python3 \
    && rm -rf /var/lib/apt/lists/* \
    && useradd --create-home --uid 10001 kairos \
    && mkdir -p /kairos/scenario /kairos/dds /kairos/security /runs && chown kairos /runs
COPY --from=build /build/bin/ /usr/local/bin/
COPY deploy/scenarios/ /kairos/scenarios/
COPY deploy/dds/ /kairos/dds-profiles/
# The tools look for deploy/dds/ relative to the source tree; in the image the profiles are here.
ENV KAIROS_DDS_PROFILES=/kairos/dds-profiles
USER kairos
WORKDIR /runs
CMD ["kairos-launch", "--help"]
