# docker compose -f docker/compose.yaml up --build
#
# The replicated topology: PostgreSQL holds the event log of every session; two RECOVER replicas
# (each with its own Prolog workers) serve any session and catch up from the log; nginx on port
# ${RECOVER_PORT:-8000} hashes on the session id so a session stays on one replica while it lives
# and moves when that replica dies (docker/nginx.conf). tests/scale/test_replicas.py runs the same
# topology without Docker (PostgreSQL + two `recover serve` + this nginx.conf on loopback ports).
#
# Settings are RECOVER_* variables (README.md, "Settings"); the ones below may be set in the shell
# or an .env file, empty means unset. For a single server on SQLite: `docker run` the image alone
# (docker/Dockerfile).
x-recover: &recover
  build:
    context: ..
    dockerfile: docker/Dockerfile
  image: recover:latest
  environment:
    RECOVER_DB: postgresql://recover:${POSTGRES_PASSWORD:-recover}@postgres:5432/recover
    RECOVER_WORKERS: ${RECOVER_WORKERS:-2}
    RECOVER_API_KEY: ${RECOVER_API_KEY:-}
    RECOVER_RECOVERY_MODE: ${RECOVER_RECOVERY_MODE:-symbolic}
    RECOVER_LLM_MODEL: ${RECOVER_LLM_MODEL:-}
    RECOVER_LLM_API_BASE: ${RECOVER_LLM_API_BASE:-}
    RECOVER_LLM_BUDGET_USD: ${RECOVER_LLM_BUDGET_USD:-5}
  depends_on:
    postgres:
      condition: service_healthy
  healthcheck:
    test: ["CMD", "python3", "-c", "import sys, urllib.request; sys.exit(0 if urllib.request.urlopen('http://127.0.0.1:8000/healthz', timeout=4).status == 200 else 1)"]
    interval: 15s
    timeout: 5s
    retries: 3
    start_period: 30s
  restart: unless-stopped

services:
  postgres:
    image: postgres:15
    environment:
      POSTGRES_USER: recover
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:-recover}
      POSTGRES_DB: recover
    volumes:
      - recover-pg:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "recover", "-d", "recover"]
      interval: 5s
      timeout: 5s
      retries: 10
    restart: unless-stopped

  recover-1: *recover
  recover-2: *recover

  nginx:
    image: nginx:1.27
    ports:
      - "${RECOVER_PORT:-8000}:8000"
    volumes:
      - ./nginx.conf:/etc/nginx/nginx.conf:ro
    depends_on:
      - recover-1
      - recover-2
    restart: unless-stopped

volumes:
  recover-pg:
