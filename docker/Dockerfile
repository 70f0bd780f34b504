# RECOVER service image.
#
# Built on the official SWI-Prolog image: it carries a current SWI-Prolog 9.x, so the bridge
# uses janus-swi (in-process, thread-safe) instead of the pyswip fallback that Debian 12's
# 9.0.4 needs. Build from the repository root:
#
#     docker build -f docker/Dockerfile -t recover .
#     docker run -p 8000:8000 -v recover-data:/data recover
#
# or `docker compose -f docker/compose.yaml up`. docker/Dockerfile.dockerignore keeps .venv,
# databases and caches out of the build context (BuildKit reads it next to this file).

ARG SWIPL_TAG=9.2.9

# ---------------------------------------------------------------------------- build stage
FROM swipl:${SWIPL_TAG} AS build

# Compilers and headers only for building janus-swi; the runtime stage does not carry them.
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      python3 python3-venv python3-dev build-essential \
 && rm -rf /var/lib/apt/lists/*

ENV VIRTUAL_ENV=/opt/venv \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1
RUN python3 -m venv "$VIRTUAL_ENV"
ENV PATH="$VIRTUAL_ENV/bin:$PATH"

# torch first, from the CPU index: the package's own `torch==2.13.0` is then already met
# (a plain `torch` from PyPI pulls several GB of CUDA libraries).
RUN pip install --upgrade pip \
 && pip install torch==2.13.0 --index-url https://download.pytorch.org/whl/cpu

WORKDIR /app
COPY . /app
# Editable install: the knowledge base finds prolog/ and ontology_ttl/ next to the sources.
RUN pip install -e '/app[janus,llm,postgres]' \
 && python -c "import janus_swi" \
 && recover compile

# ---------------------------------------------------------------------------- runtime stage
FROM swipl:${SWIPL_TAG}

RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends python3 \
 && rm -rf /var/lib/apt/lists/* \
 && groupadd --system --gid 10001 recover \
 && useradd --system --uid 10001 --gid recover --home-dir /app --shell /usr/sbin/nologin recover \
 && mkdir -p /data && chown recover:recover /data

COPY --from=build /opt/venv /opt/venv
COPY --from=build --chown=recover:recover /app /app

ENV PATH="/opt/venv/bin:$PATH" \
    PYTHONUNBUFFERED=1 \
    RECOVER_DB=/data/recover.db \
    RECOVER_PROLOG_BRIDGE=janus \
    HF_HUB_OFFLINE=1 \
    TRANSFORMERS_OFFLINE=1 \
    LITELLM_LOCAL_MODEL_COST_MAP=True

USER recover
WORKDIR /app
VOLUME ["/data"]
EXPOSE 8000

# The image has no curl: ask /healthz with the Python it already has.
HEALTHCHECK --interval=15s --timeout=5s --start-period=30s --retries=3 \
  CMD ["python3", "-c", "import sys, urllib.request; sys.exit(0 if urllib.request.urlopen('http://127.0.0.1:8000/healthz', timeout=4).status == 200 else 1)"]

CMD ["recover", "serve", "--host", "0.0.0.0", "--port", "8000"]
