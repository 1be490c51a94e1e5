# rainforge in a container: the release build, with Mesa's software Vulkan
# (lavapipe) so the same image renders on CPU nodes; on a GPU node the
# container runtime adds the vendor's Vulkan driver (NVIDIA: run with
# NVIDIA_DRIVER_CAPABILITIES=graphics,compute,utility, or all) and wgpu
# picks it over lavapipe.
#
#   docker build -t rainforge .
#   docker run --rm -v "$PWD/out:/data" rainforge \
#       dataset /opt/rainforge/examples/datasets/rain-sweep.ron --out /data/rain-sweep

FROM rust:1-bookworm AS build
WORKDIR /src
COPY . .
RUN cargo build --release --locked -p rainforge \
    && cp target/release/rainforge /usr/local/bin/rainforge

FROM debian:bookworm-slim
RUN apt-get update \
    && apt-get install -y --no-install-recommends mesa-vulkan-drivers libvulkan1 ca-certificates \
    && rm -rf /var/lib/apt/lists/*
COPY --from=build /usr/local/bin/rainforge /usr/local/bin/rainforge
COPY examples /opt/rainforge/examples
# wgpu and Mesa want a runtime folder; the fields' disk cache goes here too
ENV XDG_RUNTIME_DIR=/tmp XDG_CACHE_HOME=/tmp/cache
WORKDIR /work
ENTRYPOINT ["rainforge"]
CMD ["--help"]
