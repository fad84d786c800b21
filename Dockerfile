# The cranetwin binary with what a case needs to render its clip (Mesa's
# lavapipe for Vulkan without a GPU, the ffmpeg CLI), the scenes, sweeps and
# assets: the image the cluster manifests in deploy/ run. Sites without Docker:
# deploy/apptainer/cranetwin.def builds the same image with Apptainer.
#   docker build -t cranetwin:latest .
#   docker run --rm -v "$PWD/out:/opt/cranetwin/out" cranetwin:latest sweep sweeps/smoke.toml
FROM rust:1.95-bookworm AS build
RUN apt-get update -qq \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends pkg-config libudev-dev \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY Cargo.toml Cargo.lock ./
COPY src src
COPY fmu fmu
COPY benches benches
COPY examples examples
COPY shaders shaders
COPY assets assets
RUN cargo build --release --locked --bin cranetwin

FROM debian:bookworm-slim
RUN apt-get update -qq \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
      mesa-vulkan-drivers libvulkan1 libudev1 ffmpeg ca-certificates \
 && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/target/release/cranetwin /usr/local/bin/cranetwin
WORKDIR /opt/cranetwin
COPY assets assets
COPY scenes scenes
COPY sweeps sweeps
ENV CRANETWIN_ASSETS=/opt/cranetwin/assets
ENTRYPOINT ["cranetwin"]
CMD ["--help"]
