# syntax=docker/dockerfile:1
# graspbench's sweep and scenario binaries with the inputs they read at run time.
# Build from the repository root (the context; /.dockerignore keeps target/, out/, .git/ out):
#
#   docker build -f deploy/Dockerfile -t graspbench:latest .
#
# Run (the working directory is /graspbench, where scenarios/, sweeps/ and assets/ are):
#
#   docker run --rm -v "$PWD/out:/results" graspbench:latest \
#     sweep sweeps/ci_tiny.ron --out /results/ci_tiny --quiet
#
# The cache mounts need BuildKit (the default builder since Docker 23; podman/buildah support
# them too).

ARG RUST_IMAGE=rust:1.95-bookworm
ARG RUNTIME_IMAGE=debian:bookworm-slim

FROM ${RUST_IMAGE} AS builder
WORKDIR /src
# The whole package: Cargo.toml names benches/ and tests/ targets, which cargo looks for even
# when it builds only the binaries.
COPY . .
RUN --mount=type=cache,id=graspbench-cargo-registry,target=/usr/local/cargo/registry \
    --mount=type=cache,id=graspbench-target,target=/src/target \
    cargo build --release --locked --bin sweep --bin scenario \
 && mkdir -p /out \
 && cp target/release/sweep target/release/scenario /out/

FROM ${RUNTIME_IMAGE}
# tini as PID 1: forwards SIGTERM (pod deletion, docker stop) to the binary, which installs no
# handler of its own and as PID 1 would ignore it.
RUN apt-get update \
 && apt-get install -y --no-install-recommends tini \
 && rm -rf /var/lib/apt/lists/* \
 && groupadd --gid 10001 graspbench \
 && useradd --uid 10001 --gid 10001 --no-create-home --home-dir /graspbench --shell /usr/sbin/nologin graspbench
COPY --from=builder /out/sweep /out/scenario /usr/local/bin/
WORKDIR /graspbench
COPY scenarios/ scenarios/
COPY sweeps/ sweeps/
COPY assets/ assets/
# The binaries' default output folder (out/ under the working directory) is writable.
RUN mkdir out && chown graspbench:graspbench out
USER 10001:10001
ENTRYPOINT ["/usr/bin/tini", "--"]
CMD ["sweep", "--help"]
