# grasp-server with Docker Compose (or podman-compose):
#   docker compose -f deploy/compose.yaml up -d --build
# gRPC on 127.0.0.1:50051, the HTTP/JSON API and viewer on 127.0.0.1:8080 and Prometheus metrics
# on 127.0.0.1:9464 of the host; publish on other
# interfaces only behind TLS and tokens (docs/security.md).
name: grasp
services:
  grasp-server:
    image: grasp-server:dev
    build:
      context: ..
      dockerfile: Dockerfile
    environment:
      # The image listens on 0.0.0.0:50051, 0.0.0.0:8080 and 0.0.0.0:9464 inside the container.
      GRASP_THREADS: "2"            # = the CPU limit below; 0 would count the host's cores
      GRASP_GRACE_PERIOD_S: "20"    # calls in flight get 20 s to finish after SIGTERM
      GRASP_LOG_FORMAT: json
    ports:
      - "127.0.0.1:50051:50051"
      - "127.0.0.1:8080:8080"
      - "127.0.0.1:9464:9464"
    healthcheck:
      test: ["CMD", "grasp-client", "health", "--address", "127.0.0.1:50051", "--deadline", "2", "--retries", "1"]
      interval: 10s
      timeout: 3s
      retries: 3
      start_period: 5s
    # SIGTERM, then SIGKILL only after the grace period plus a margin.
    stop_signal: SIGTERM
    stop_grace_period: 30s
    restart: unless-stopped
    read_only: true
    security_opt:
      - no-new-privileges:true
    cap_drop: [ALL]
    deploy:
      resources:
        limits:
          cpus: "2"
          memory: 512M
        reservations:
          cpus: "0.5"
          memory: 128M
