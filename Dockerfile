# syntax=docker/dockerfile:1
# torchdoor on CPU: the runtime (no dev extra), the main job as the default command.
#   docker build -t torchdoor .
#   docker run --rm torchdoor                                            # main job, runs in a volume
#   mkdir -p runs && docker run --rm --user "$(id -u):$(id -g)" -v "$PWD/runs:/home/torchdoor/runs" torchdoor
#   docker run --rm torchdoor python -m torchdoor.learn --robot iiwa --task drawer --seed 3
# Build arguments (README: Docker): TORCH_INDEX_URL (torch's CPU wheel index), WHEELS (a folder of
# the build context whose wheels pip takes first; with torch's wheel in it the build needs no torch
# index), and a CA bundle as the build secret "cacert" (--secret id=cacert,src=FILE: mounted for the
# pip steps only, never in the image). HTTP(S)_PROXY / PIP_INDEX_URL are passed as build arguments.
FROM python:3.11-slim AS base
ARG TORCH_VERSION=2.13.0
ARG TORCH_INDEX_URL=https://download.pytorch.org/whl/cpu
ARG WHEELS=""
ARG PIP_INDEX_URL
ENV PIP_NO_CACHE_DIR=1 PIP_DISABLE_PIP_VERSION_CHECK=1 PYTHONUNBUFFERED=1
# CPU-only torch: from the wheel folder when given (its own dependencies from the package index;
# a local "+cpu" build sorts above the index's), else from its CPU index (pip would otherwise pick
# the CUDA build)
RUN --mount=type=secret,id=cacert --mount=type=bind,source=.,target=/context \
    if [ -s /run/secrets/cacert ]; then export PIP_CERT=/run/secrets/cacert; fi; \
    if [ -n "$WHEELS" ]; then \
        pip install --find-links "/context/$WHEELS" "torch==$TORCH_VERSION"; \
    else \
        pip install "torch==$TORCH_VERSION" --index-url "$TORCH_INDEX_URL"; \
    fi

# the dependency layer: only pyproject.toml and an empty package (version, no code, an empty
# README), so editing code or the README keeps it cached
WORKDIR /tmp/torchdoor-deps
COPY pyproject.toml ./
RUN --mount=type=secret,id=cacert --mount=type=bind,source=.,target=/context \
    if [ -s /run/secrets/cacert ]; then export PIP_CERT=/run/secrets/cacert; fi; \
    links=""; if [ -n "$WHEELS" ]; then links="--find-links /context/$WHEELS"; fi; \
    mkdir -p torchdoor/apps torchdoor/backends/pybullet torchdoor/backends/mujoco torchdoor/training torchdoor/tasks torchdoor/rollout urdf configs/tasks/variants configs/robots && touch README.md \
    && echo '__version__ = "0"' > torchdoor/__init__.py \
    && pip install $links "setuptools>=77" wheel . && pip uninstall -y torchdoor \
    && cd / && rm -rf /tmp/torchdoor-deps
WORKDIR /

# the package, built into a wheel in a stage of its own: the image gets the wheel's install, not a
# second copy of the source
FROM base AS wheel
# a C++ compiler for the step plugin (the inner loop inside PyBullet), in this stage only: the
# image gets the compiled wheel
RUN apt-get update && apt-get install -y --no-install-recommends g++ \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY pyproject.toml setup.py README.md ./
COPY torchdoor ./torchdoor
COPY urdf ./urdf
COPY configs ./configs
RUN pip wheel --no-deps --no-build-isolation -w /dist .

FROM base
RUN --mount=type=bind,from=wheel,source=/dist,target=/dist pip install --no-deps /dist/*.whl
RUN useradd --create-home torchdoor
USER torchdoor
WORKDIR /home/torchdoor
# made (and so owned) by the image's user before it is declared a volume: an anonymous volume
# (docker run without -v) starts as a copy of it, writable by that user
RUN mkdir -p /home/torchdoor/runs
VOLUME ["/home/torchdoor/runs"]
CMD ["python", "-m", "torchdoor.learn"]
