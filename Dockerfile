# grasp-server and grasp-client in a small Debian 12 image.
#   docker build -t grasp-server:dev .            (or scripts/container-image, docker or podman)
#   docker run --rm -p 127.0.0.1:50051:50051 -p 127.0.0.1:8080:8080 grasp-server:dev
# Stage 1 builds with the -dev packages and runs the unit tests; the image fails to build if any
# fails. Stage 2 carries only the runtime libraries, the two binaries and the default data.

FROM debian:bookworm-slim AS build
RUN apt-get update -qq \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
      g++ make cmake pkg-config ca-certificates \
      libeigen3-dev libnlopt-cxx-dev libnlopt-dev libgtest-dev libgmock-dev \
      libgrpc++-dev libprotobuf-dev protobuf-compiler protobuf-compiler-grpc grpc-proto \
      libspdlog-dev libfmt-dev prometheus-cpp-dev libcli11-dev libssl-dev libcpp-httplib-dev \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY CMakeLists.txt CMakePresets.json ./
COPY core core
COPY cmake cmake
COPY proto proto
COPY server server
COPY client client
COPY tests tests
COPY scripts scripts
COPY data data
COPY fuzz/corpus fuzz/corpus
# (the service tests check the HTTP rules for grpc-gateway against the server's routes)
COPY deploy/grpc-gateway deploy/grpc-gateway
# Warnings as errors are the dev preset's job: GCC 12 at -O2 warns falsely (-Wrestrict) in
# libstdc++'s string code.
RUN cmake -S . -B /build -DCMAKE_BUILD_TYPE=Release -DGRASP_BUILD_TESTS=ON \
      -DGRASP_BUILD_BENCHMARKS=OFF >/dev/null \
 && cmake --build /build -j "$(nproc)" \
      --target grasp-server grasp-client grasp_core_tests grasp_service_tests \
 && /build/core/grasp_core_tests --gtest_brief=1 \
 && /build/server/grasp_service_tests --gtest_brief=1 \
 && strip /build/server/grasp-server /build/client/cpp/grasp-client

FROM debian:bookworm-slim AS runtime
RUN apt-get update -qq \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
      libgrpc++1.51 libprotobuf32 libspdlog1.10 libfmt9 libnlopt0 libssl3 \
      libprometheus-cpp-core1.0 libprometheus-cpp-pull1.0 libcpp-httplib0.11 libjs-three \
 && apt-get clean \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/* /var/log/apt /var/log/dpkg.log \
           /usr/share/doc/* /usr/share/man/* /usr/share/locale/* \
 && useradd --system --uid 10001 --no-create-home --shell /usr/sbin/nologin grasp
COPY --from=build /build/server/grasp-server /build/client/cpp/grasp-client /usr/local/bin/
COPY --from=build /src/data /usr/share/grasp/data
USER 10001:10001
# 50051: gRPC (grasp.v1, grpc.health.v1); 8080: HTTP/JSON API and the viewer; 9464: Prometheus.
EXPOSE 50051 8080 9464
# The server listens on loopback unless told otherwise; in a container it must be 0.0.0.0.
ENV GRASP_ADDRESS=0.0.0.0:50051 \
    GRASP_HTTP_ADDRESS=0.0.0.0:8080 \
    GRASP_METRICS_ADDRESS=0.0.0.0:9464
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s --retries=3 \
  CMD ["grasp-client", "health", "--address", "127.0.0.1:50051", "--deadline", "2", "--retries", "1"]
STOPSIGNAL SIGTERM
ENTRYPOINT ["grasp-server"]
