# The slip-bench image of the cluster recipes (deploy/k8s). Build from the repository root:
#   docker build -f deploy/Dockerfile -t slip-bench .
FROM rust:1-slim-bookworm AS build
WORKDIR /src
COPY . .
RUN cargo build --release --locked -p slip-bench

FROM debian:bookworm-slim
COPY --from=build /src/target/release/slip-bench /usr/local/bin/slip-bench
# slip-bench finds its scenarios in ./assets.
COPY --from=build /src/assets /opt/climb/assets
WORKDIR /opt/climb
ENTRYPOINT []
